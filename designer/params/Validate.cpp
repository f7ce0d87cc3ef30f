#include "designer/params/Validate.hpp"

#include <fmt/format.h>

#include <cmath>
#include <initializer_list>
#include <numbers>
#include <set>
#include <string>

#include "designer/core/Text.hpp"
#include "designer/params/Parameters.hpp"

namespace designer::params {
namespace {

using core::format_number;

constexpr int kMaxFlights = 6;
/// The root under the filling zone keeps at least this share of D as its diameter.
constexpr double kMinFillingRootShare = 0.2;
/// The bore's cone step is zero or at least this wide, and so are the strips of filling zone
/// beside the hopper opening (there zero made slivers too, random seed 229), mm: a strip of
/// 0.5 mm meshed at 10 mm has angles of 8 deg, one of 0.08 mm at 8.8 mm has 0.9 deg.
constexpr double kMinGapMm = 0.5;

class Checker {
 public:
  Checker(const FeedZoneSpec& spec, std::vector<core::Issue>& issues) : spec_(spec), issues_(issues) {}

  /// Value of a key in the file's unit.
  double operator()(std::string_view key) const { return find_parameter(key)->get(spec_); }

  /// Records "<key> = <value>: <rule>" unless `ok`, or unless a key in `involved` (or `key`
  /// itself) already has an issue.
  void require(bool ok, std::string_view key, const std::string& rule,
               std::initializer_list<std::string_view> involved = {}) {
    if (bad_.contains(std::string(key))) return;
    for (auto other : involved) {
      if (bad_.contains(std::string(other))) return;
    }
    if (ok) return;
    const auto* info = find_parameter(key);
    issues_.push_back({std::string(key), fmt::format("= {}: {}", format_value(*info, info->get(spec_)), rule)});
    bad_.insert(std::string(key));
  }

 private:
  const FeedZoneSpec& spec_;
  std::vector<core::Issue>& issues_;
  std::set<std::string> bad_;
};

}  // namespace

std::vector<core::Issue> validate(const FeedZoneSpec& spec) {
  std::vector<core::Issue> issues;
  Checker check(spec, issues);

  // Each value on its own.
  for (const auto& info : geometry_parameters()) {
    const double value = info.get(spec);
    if (info.type == ParameterType::length_mm) {
      if (info.key == kFillingExtraDepthKey) {  // 0 switches the conical root off
        check.require(std::isfinite(value) && value >= 0, info.key, "must be a finite length >= 0 mm");
      } else {
        check.require(std::isfinite(value) && value > 0, info.key, "must be a finite length > 0 mm");
      }
    }
  }
  check.require(check("barrel.phi_z_deg") > 0 && check("barrel.phi_z_deg") < 90, "barrel.phi_z_deg",
                "must be > 0 and < 90 degrees (half-angle of the cone)");
  check.require(check("barrel.grooves.count") >= 0 && check("barrel.grooves.count") <= 64, "barrel.grooves.count",
                "must be between 0 (smooth) and 64");
  check.require(check("screw.flights") >= 1 && check("screw.flights") <= kMaxFlights, "screw.flights",
                fmt::format("must be between 1 and {}", kMaxFlights));
  check.require(check("mesh.max_size_mm") >= 0.5 && check("mesh.max_size_mm") <= 50, "mesh.max_size_mm",
                "must be between 0.5 and 50 mm");
  check.require(check("mesh.points_per_circle") >= 36 && check("mesh.points_per_circle") <= 360,
                "mesh.points_per_circle",
                "must be between 36 and 360 (fewer edges per circle make the mesh's chord error "
                "exceed the 0.5 % volume check)");

  // Relations between values, in the file's units.
  const double d = check("barrel.d_mm");
  const double d_z_max = check("barrel.d_z_max_mm");
  check.require(d_z_max >= d, "barrel.d_z_max_mm",
                fmt::format("must be >= barrel.d_mm ({} mm): the filling zone cannot be "
                            "narrower than the nominal bore",
                            format_number(d)),
                {"barrel.d_mm"});
  // Features closer than kMinGapMm leave a strip that meshes into slivers (random property
  // cases found a 0.006 mm cone step and a 0.08 mm strip beside the throat).
  const auto gap_ok = [](double gap) { return gap <= 1e-9 || gap >= kMinGapMm - 1e-9; };
  check.require(d_z_max < d || gap_ok((d_z_max - d) / 2), "barrel.d_z_max_mm",
                fmt::format("must be = barrel.d_mm ({0} mm, no cone) or >= {1} mm: a cone with a step "
                            "under {2} mm meshes into slivers",
                            format_number(d), format_number(d + 2 * kMinGapMm), format_number(kMinGapMm)),
                {"barrel.d_mm"});
  const double wall = check("barrel.wall_thickness_mm");
  const double cone_end_mm = cone_end(spec.barrel) * 1e3;
  const double length = check("barrel.length_mm");
  check.require(
      length > cone_end_mm, "barrel.length_mm",
      fmt::format("must be > {} mm, the end of the cone (filling zone + cone length)", format_number(cone_end_mm)),
      {"barrel.d_mm", "barrel.d_z_max_mm", "barrel.phi_z_deg", "barrel.filling_length_mm"});

  const int grooves = spec.barrel.grooves.count;
  if (grooves > 0) {
    check.require(check("barrel.grooves.depth_mm") < wall, "barrel.grooves.depth_mm",
                  fmt::format("must be < barrel.wall_thickness_mm ({} mm)", format_number(wall)),
                  {"barrel.wall_thickness_mm"});
    // A groove of chord width w spans 2·asin(w/D) of the bore; n of them must leave lands.
    const double share = grooves == 1 ? d : d * std::sin(std::numbers::pi / grooves);
    check.require(check("barrel.grooves.width_mm") < share, "barrel.grooves.width_mm",
                  fmt::format("must be < {} mm, the share of the bore's circumference of each of "
                              "{} grooves (D sin(180 deg / count))",
                              format_number(std::round(share * 1000) / 1000), grooves),
                  {"barrel.d_mm", "barrel.grooves.count"});
    const double room = length - cone_end_mm;
    check.require(
        check("barrel.grooves.length_beyond_cone_mm") <= room + 1e-9, "barrel.grooves.length_beyond_cone_mm",
        fmt::format("must be <= {} mm, the nominal bore left after the cone",
                    format_number(std::round(room * 1000) / 1000)),
        {"barrel.length_mm", "barrel.d_mm", "barrel.d_z_max_mm", "barrel.phi_z_deg", "barrel.filling_length_mm"});
  }

  const double filling = check("barrel.filling_length_mm");
  check.require(check("hopper.opening_length_mm") <= filling - 2 * kMinGapMm + 1e-9, "hopper.opening_length_mm",
                fmt::format("must be <= {} mm: the opening lies centred over the filling zone "
                            "(barrel.filling_length_mm = {} mm) and leaves at least {} mm of it at each end "
                            "(less meshes into slivers)",
                            format_number(filling - 2 * kMinGapMm), format_number(filling), format_number(kMinGapMm)),
                {"barrel.filling_length_mm"});
  check.require(check("hopper.opening_width_mm") < d_z_max, "hopper.opening_width_mm",
                fmt::format("must be < barrel.d_z_max_mm ({} mm)", format_number(d_z_max)), {"barrel.d_z_max_mm"});
  check.require(check("hopper.top_length_mm") >= check("hopper.opening_length_mm"), "hopper.top_length_mm",
                fmt::format("must be >= hopper.opening_length_mm ({} mm): the funnel widens upwards",
                            format_number(check("hopper.opening_length_mm"))),
                {"hopper.opening_length_mm"});
  check.require(check("hopper.top_width_mm") >= check("hopper.opening_width_mm"), "hopper.top_width_mm",
                fmt::format("must be >= hopper.opening_width_mm ({} mm): the funnel widens upwards",
                            format_number(check("hopper.opening_width_mm"))),
                {"hopper.opening_width_mm"});

  const double flights = check("screw.flights");
  const double flight_width = check("screw.flight_width_mm");
  check.require(check("screw.pitch_mm") > flight_width * flights, "screw.pitch_mm",
                fmt::format("must be > screw.flight_width_mm x screw.flights ({} mm): flights "
                            "must leave a channel",
                            format_number(flight_width * flights)),
                {"screw.flight_width_mm", "screw.flights"});
  check.require(check("screw.flight_depth_mm") < d / 2, "screw.flight_depth_mm",
                fmt::format("must be < barrel.d_mm / 2 ({} mm)", format_number(d / 2)), {"barrel.d_mm"});
  check.require(check("screw.clearance_mm") < check("screw.flight_depth_mm"), "screw.clearance_mm",
                fmt::format("must be < screw.flight_depth_mm ({} mm)", format_number(check("screw.flight_depth_mm"))),
                {"screw.flight_depth_mm"});
  const double extra = check(kFillingExtraDepthKey);
  if (extra > 0) {
    const double room = d / 2 - check("screw.flight_depth_mm") - kMinFillingRootShare * d / 2;
    check.require(extra < room, kFillingExtraDepthKey,
                  fmt::format("must be < {} mm: the root under the filling zone keeps a diameter of at least "
                              "{} x barrel.d_mm",
                              format_number(std::round(room * 1000) / 1000), format_number(kMinFillingRootShare)),
                  {"barrel.d_mm", "screw.flight_depth_mm"});
    check.require(d_z_max > d, kFillingExtraDepthKey,
                  "must be 0 when barrel.d_z_max_mm = barrel.d_mm: the root is conical under the barrel's cone, "
                  "and there is none",
                  {"barrel.d_mm", "barrel.d_z_max_mm"});
  }
  check.require(check("screw.length_mm") <= length, "screw.length_mm",
                fmt::format("must be <= barrel.length_mm ({} mm)", format_number(length)), {"barrel.length_mm"});
  check.require(check("screw.length_mm") >= check("screw.pitch_mm") + 2 * flight_width, "screw.length_mm",
                fmt::format("must be >= one pitch plus two flight widths ({} mm)",
                            format_number(check("screw.pitch_mm") + 2 * flight_width)),
                {"screw.pitch_mm", "screw.flight_width_mm"});
  return issues;
}

}  // namespace designer::params
