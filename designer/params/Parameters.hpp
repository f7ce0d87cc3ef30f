#pragma once
// The registry of geometry parameters: one row per key of the study file. It drives
// loading (unknown keys are rejected), the canonical dump, command-line overrides, the
// help text and, later, sweeps over any parameter. Values cross this boundary in the
// file's units (mm, degrees, counts, 0/1 for flags); the structs hold SI.

#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "designer/core/Error.hpp"
#include "designer/params/FeedZoneSpec.hpp"

namespace designer::params {

enum class ParameterType { length_mm, angle_deg, count, flag };

/// The one geometry parameter that may be 0 (no conical root). A study dumps it only when it
/// is set, because the dump is part of evaluation and journal identities, which studies
/// written before it existed keep.
inline constexpr std::string_view kFillingExtraDepthKey = "screw.filling_extra_depth_mm";

struct ParameterInfo {
  std::string_view key;  ///< "barrel.d_z_max_mm": section path + name with unit suffix
  ParameterType type;
  std::string_view help;               ///< meaning and source of the default ([paper]/[choice])
  double (*get)(const FeedZoneSpec&);  ///< value in the file's unit
  void (*set)(FeedZoneSpec&, double);  ///< from a value in the file's unit
};

/// All geometry parameters, in the order of the canonical study file.
[[nodiscard]] std::span<const ParameterInfo> geometry_parameters();

/// The parameter with this key, or nullptr.
[[nodiscard]] const ParameterInfo* find_parameter(std::string_view key);

/// As find_parameter, but a command line may also name a parameter by its last part when
/// that is unique ("phi_z_deg" for "barrel.phi_z_deg"); nullptr if none or ambiguous.
[[nodiscard]] const ParameterInfo* resolve_parameter(std::string_view key);

/// Why resolve_parameter found nothing: "unknown parameter 'k' (see designer params)", or
/// that a short name is ambiguous, with the full names it could mean.
[[nodiscard]] std::string unresolved_message(std::string_view key);

/// The value as it is written in a study file ("35", "true").
[[nodiscard]] std::string format_value(const ParameterInfo& info, double value);

/// Parses a command-line value ("50", "true") for this parameter; an issue if it is the
/// wrong type. Range checks are validate()'s job.
[[nodiscard]] std::optional<double> parse_value(const ParameterInfo& info, std::string_view text,
                                                std::string_view where, std::vector<core::Issue>& issues);

}  // namespace designer::params
