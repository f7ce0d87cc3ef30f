#pragma once

#include <string>

#include "designer/params/FeedZoneSpec.hpp"

namespace designer::report {

/// SVG drawing of the axial half-section (the plane through the axis and the hopper):
/// barrel wall with the hopper opening and funnel, bore profile with cone and grooves,
/// screw root and flights, and the main dimensions. Drawn from the parameters, so it is
/// the design intent that the CAD model is checked against.
[[nodiscard]] std::string half_section_svg(const params::FeedZoneSpec& spec, const std::string& title);

}  // namespace designer::report
