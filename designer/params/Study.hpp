#pragma once
// A study: one base design, optional sweep axes over geometry parameters, and where each
// value came from (for messages that point into the file).

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "designer/core/Error.hpp"
#include "designer/params/FeedZoneSpec.hpp"

namespace designer::params {

struct SweepAxis {
  std::string key;             ///< a geometry parameter key, e.g. "barrel.d_z_max_mm"
  std::vector<double> values;  ///< in the key's file unit
};

/// Screw speeds designer accepts, 1/min (--rpm, speeds_rpm).
inline constexpr double kRpmMin = 10, kRpmMax = 300;

struct Study {
  std::string name = "default";  ///< names the results folder; [a-z0-9_-]
  std::string description;
  /// Every design point is evaluated for each of these (material names of the library):
  /// by default virgin and regrind of one polymer, whose ratio is R.
  std::vector<std::string> materials = {"pe-hd-virgin", "pe-hd-regrind"};
  /// Screw speeds (1/min) of the process window that designer optimize reports for the
  /// standard and the optimum geometry; empty: none (one speed, --rpm).
  std::vector<double> speeds_rpm;
  FeedZoneSpec geometry;                      ///< the base design
  std::vector<SweepAxis> sweep;               ///< full grid over all axes; empty = the base design only
  std::map<std::string, std::string> origin;  ///< key -> "file:line" it was read from
};

/// One point of a study's grid: the base design with the sweep values applied.
struct DesignPoint {
  std::string label;  ///< "d_z_max_mm=38" (sweep values), or "base"
  FeedZoneSpec spec;
};

/// Reads a study file. Every problem of the file (syntax, unknown key, wrong type) is
/// reported at once as an InputError whose issues name the file and line.
[[nodiscard]] Study load_study(const std::filesystem::path& path);

/// Sets one geometry parameter from text (a command-line flag); issues on a bad key/type.
void set_parameter(Study& study, std::string_view key, std::string_view text, std::string_view where,
                   std::vector<core::Issue>& issues);

/// All design points of the study's grid, in sweep order (last axis fastest).
[[nodiscard]] std::vector<DesignPoint> design_points(const Study& study);

/// validate() for every design point, with file positions and point labels in the issues.
[[nodiscard]] std::vector<core::Issue> validate_study(const Study& study);

/// The canonical study file: every parameter with its value, fixed order, no comments
/// beyond a header, so that equal studies give equal text (and equal hashes).
[[nodiscard]] std::string dump_study(const Study& study);

}  // namespace designer::params
