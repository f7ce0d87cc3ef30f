#pragma once
// The section an evaluation simulates: the design cut by the fidelity (a shorter section, a
// lower hopper), its meshes (built once per section, geometry/<hash>/), the meshes' extent
// that the case's box and insertion volume are fitted to, and the zone the section flux is
// measured in.

#include <cmath>
#include <filesystem>
#include <map>
#include <string>

#include "designer/conveying/Request.hpp"
#include "designer/conveying/Settings.hpp"
#include "designer/params/FeedZoneSpec.hpp"

namespace designer::conveying {

/// The design as simulated at these settings (a shorter section, a lower hopper).
[[nodiscard]] params::FeedZoneSpec simulated_design(const params::FeedZoneSpec& design, const Settings& settings);

// For the conveying module's own files, not for other modules.
namespace detail {

/// The section as a study file's text: what its hash and the records name it by.
[[nodiscard]] std::string spec_text(const params::FeedZoneSpec& spec);

/// The meshes of the simulated section, built once per section (<out>/geometry/<hash>/).
[[nodiscard]] std::filesystem::path meshes_for(const params::FeedZoneSpec& spec, const Context& context);

struct Box {
  double lo[3] = {INFINITY, INFINITY, INFINITY};
  double hi[3] = {-INFINITY, -INFINITY, -INFINITY};
};

/// Bounding box (m) of every mesh in mesh_report.json, by name.
[[nodiscard]] std::map<std::string, Box> mesh_boxes(const std::filesystem::path& geometry_dir);

/// Union of the bounding boxes of the meshes particles can reach.
[[nodiscard]] Box mesh_box(const std::map<std::string, Box>& boxes, const std::filesystem::path& geometry_dir);

/// How far the hopper walls (their feed column) reach above the insertion face, m.
[[nodiscard]] double insertion_headroom(const std::map<std::string, Box>& boxes);

/// Where the section flux is measured: from the downstream edge of the hopper opening (no
/// material enters below it, so every cross-section carries the same steady flow) to just
/// before the outlet, cut to whole leads of the flight from the outlet back, so that the
/// flights' share of the zone does not pulse as the screw turns. A section shorter than one
/// lead keeps what there is.
struct FluxZone {
  double zlo = 0, zhi = 0;
  [[nodiscard]] double length() const { return zhi - zlo; }
};

/// The flux zone of a section for particles of up to `r_max` bounding radius (m).
[[nodiscard]] FluxZone flux_zone(const params::FeedZoneSpec& spec, double r_max);

}  // namespace detail
}  // namespace designer::conveying
