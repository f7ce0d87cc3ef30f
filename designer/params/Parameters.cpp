#include "designer/params/Parameters.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <numbers>

#include "designer/core/Text.hpp"

namespace designer::params {
namespace {

constexpr double kMm = 1e-3;
constexpr double kDeg = std::numbers::pi / 180.0;

// One macro per type keeps each row to its key, its field and its help text.
#define LENGTH(KEY, FIELD, HELP)                                                              \
  ParameterInfo {                                                                             \
    KEY, ParameterType::length_mm, HELP, [](const FeedZoneSpec& s) { return s.FIELD / kMm; }, \
        [](FeedZoneSpec& s, double v) { s.FIELD = v * kMm; }                                  \
  }
#define ANGLE(KEY, FIELD, HELP)                                                                \
  ParameterInfo {                                                                              \
    KEY, ParameterType::angle_deg, HELP, [](const FeedZoneSpec& s) { return s.FIELD / kDeg; }, \
        [](FeedZoneSpec& s, double v) { s.FIELD = v * kDeg; }                                  \
  }
#define COUNT(KEY, FIELD, HELP)                                                                          \
  ParameterInfo {                                                                                        \
    KEY, ParameterType::count, HELP, [](const FeedZoneSpec& s) { return static_cast<double>(s.FIELD); }, \
        [](FeedZoneSpec& s, double v) { s.FIELD = static_cast<int>(std::lround(v)); }                    \
  }
#define FLAG(KEY, FIELD, HELP)                                                                 \
  ParameterInfo {                                                                              \
    KEY, ParameterType::flag, HELP, [](const FeedZoneSpec& s) { return s.FIELD ? 1.0 : 0.0; }, \
        [](FeedZoneSpec& s, double v) { s.FIELD = v != 0.0; }                                  \
  }

const std::array kParameters{
    LENGTH("barrel.d_mm", barrel.d, "nominal bore and screw diameter D [paper: 35]"),
    LENGTH("barrel.d_z_max_mm", barrel.d_z_max,
           "filling-zone bore diameter D_Z,max, >= D [paper: 38 standard, 50, 65]"),
    ANGLE("barrel.phi_z_deg", barrel.phi_z,
          "compression-cone half-angle phi_Z (barrel wall to axis) [paper: 5-15, 10 typical; "
          "half-angle is our choice]; cone length = (D_Z,max - D) / (2 tan phi_Z)"),
    LENGTH("barrel.filling_length_mm", barrel.filling_length,
           "axial length of the filling zone under the hopper [choice]"),
    LENGTH("barrel.length_mm", barrel.length,
           "modelled barrel length from the closed back wall to the outlet [choice]"),
    LENGTH("barrel.wall_thickness_mm", barrel.wall_thickness,
           "barrel wall at the filling zone; the tube's outer diameter is D_Z,max + 2x this "
           "[choice]"),
    COUNT("barrel.grooves.count", barrel.grooves.count,
          "axial grooves from the start of the cone; 0 = smooth cone and bore [choice]"),
    LENGTH("barrel.grooves.width_mm", barrel.grooves.width,
           "groove width, rectangular profile with parallel side walls [choice]"),
    LENGTH("barrel.grooves.depth_mm", barrel.grooves.depth,
           "groove depth below the local bore, constant along the groove [choice]"),
    LENGTH("barrel.grooves.length_beyond_cone_mm", barrel.grooves.length_beyond_cone,
           "how far the grooves run into the nominal bore after the cone (3 D) [choice]"),
    LENGTH("hopper.opening_length_mm", hopper.opening_length,
           "axial length of the rectangular hopper opening, centred on the filling zone "
           "[choice]"),
    LENGTH("hopper.opening_width_mm", hopper.opening_width, "width of the hopper opening across the axis [choice]"),
    LENGTH("hopper.height_mm", hopper.height, "height of the hopper funnel above the barrel [choice]"),
    LENGTH("hopper.top_length_mm", hopper.top_length, "axial length of the funnel's top [choice]"),
    LENGTH("hopper.top_width_mm", hopper.top_width, "width of the funnel's top [choice]"),
    LENGTH("hopper.wall_thickness_mm", hopper.wall_thickness, "hopper sheet thickness [choice]"),
    COUNT("screw.flights", screw.flights, "number of flights, 1 to 6 [paper: single-flighted]"),
    LENGTH("screw.pitch_mm", screw.pitch, "lead of each flight (pitch = D) [choice]"),
    LENGTH("screw.flight_depth_mm", screw.flight_depth,
           "channel depth in the nominal bore; root diameter = D - 2x this [choice]"),
    LENGTH("screw.flight_width_mm", screw.flight_width, "flight land width, measured axially (0.1 D) [choice]"),
    LENGTH("screw.clearance_mm", screw.clearance, "radial gap between flight tip and nominal bore [choice]"),
    LENGTH("screw.length_mm", screw.length, "screw length from the back wall, <= barrel length [choice]"),
    LENGTH("screw.filling_extra_depth_mm", screw.filling_extra_depth,
           "extra channel depth under the filling zone: the root there is D - 2x (flight depth + this) and "
           "runs conically under the barrel's cone to the nominal root; 0 = cylindrical root [choice]"),
    LENGTH("mesh.max_size_mm", mesh.max_size, "largest triangle edge of the DEM meshes [paper: 7]"),
    COUNT("mesh.points_per_circle", mesh.points_per_circle,
          "edges per full circle on curved faces; 40 keeps the chord error of volumes < 0.5 % "
          "[choice]"),
};

#undef LENGTH
#undef ANGLE
#undef COUNT
#undef FLAG

}  // namespace

std::span<const ParameterInfo> geometry_parameters() {
  return kParameters;
}

const ParameterInfo* find_parameter(std::string_view key) {
  for (const auto& info : kParameters) {
    if (info.key == key) return &info;
  }
  return nullptr;
}

const ParameterInfo* resolve_parameter(std::string_view key) {
  if (const auto* exact = find_parameter(key)) return exact;
  const ParameterInfo* found = nullptr;
  for (const auto& info : kParameters) {
    if (info.key.size() > key.size() && info.key.ends_with(key) && info.key[info.key.size() - key.size() - 1] == '.') {
      if (found != nullptr) return nullptr;  // two sections have it: the user must say which
      found = &info;
    }
  }
  return found;
}

std::string unresolved_message(std::string_view key) {
  std::string candidates;
  for (const auto& info : kParameters) {
    if (info.key.size() > key.size() && info.key.ends_with(key) && info.key[info.key.size() - key.size() - 1] == '.') {
      candidates += fmt::format("{}{}", candidates.empty() ? "" : ", ", info.key);
    }
  }
  if (candidates.empty()) return fmt::format("unknown parameter '{}' (see designer params)", key);
  return fmt::format("'{}' is ambiguous: say which of {}", key, candidates);
}

std::string format_value(const ParameterInfo& info, double value) {
  switch (info.type) {
    case ParameterType::flag:
      return value != 0.0 ? "true" : "false";
    case ParameterType::count:
      return fmt::format("{}", std::lround(value));
    default:
      return core::format_number(value);
  }
}

std::optional<double> parse_value(const ParameterInfo& info, std::string_view text, std::string_view where,
                                  std::vector<core::Issue>& issues) {
  const auto fail = [&](std::string_view expected) -> std::optional<double> {
    issues.push_back({std::string(where), fmt::format("= {}: wrong type, expected {}", text, expected)});
    return std::nullopt;
  };
  if (info.type == ParameterType::flag) {
    if (text == "true") return 1.0;
    if (text == "false") return 0.0;
    return fail("true or false");
  }
  if (text == "nan" || text == "NaN") return std::nan("");
  const auto value = core::parse_number(text);
  if (!value) return fail(info.type == ParameterType::count ? "an integer" : "a number");
  if (info.type == ParameterType::count && *value != std::floor(*value)) return fail("an integer");
  return *value;
}

}  // namespace designer::params
