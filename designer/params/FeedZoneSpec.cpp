#include "designer/params/FeedZoneSpec.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace designer::params {

double cone_length(const BarrelSpec& barrel) {
  return (barrel.d_z_max - barrel.d) / (2.0 * std::tan(barrel.phi_z));
}

double cone_end(const BarrelSpec& barrel) {
  return barrel.filling_length + cone_length(barrel);
}

double groove_end(const BarrelSpec& barrel) {
  return cone_end(barrel) + barrel.grooves.length_beyond_cone;
}

double barrel_outer_diameter(const BarrelSpec& barrel) {
  return barrel.d_z_max + 2.0 * barrel.wall_thickness;
}

double screw_root_diameter(const FeedZoneSpec& spec) {
  return spec.barrel.d - 2.0 * spec.screw.flight_depth;
}

double screw_filling_root_diameter(const FeedZoneSpec& spec) {
  return screw_root_diameter(spec) - 2.0 * spec.screw.filling_extra_depth;
}

bool screw_has_conical_root(const FeedZoneSpec& spec) {
  return spec.screw.filling_extra_depth > 0;
}

double screw_root_diameter_at(const FeedZoneSpec& spec, double z) {
  const double nominal = screw_root_diameter(spec), filling = screw_filling_root_diameter(spec);
  const double z_fill = spec.barrel.filling_length, z_cone = cone_end(spec.barrel);
  if (z <= z_fill) return filling;
  if (z >= z_cone) return nominal;
  return filling + (nominal - filling) * (z - z_fill) / (z_cone - z_fill);
}

std::vector<double> screw_root_kinks(const FeedZoneSpec& spec) {
  std::vector<double> kinks;
  if (!screw_has_conical_root(spec)) return kinks;
  constexpr double kApart = 1e-9;  // m: closer kinks or ends would make zero-length zones
  for (double z : {spec.barrel.filling_length, cone_end(spec.barrel)}) {
    const double previous = kinks.empty() ? 0.0 : kinks.back();
    if (z > previous + kApart && z < spec.screw.length - kApart) kinks.push_back(z);
  }
  return kinks;
}

bool screw_is_swept(const FeedZoneSpec& spec) {
  return spec.screw.flights == 1 && !screw_has_conical_root(spec);
}

double screw_flight_end_gap(const FeedZoneSpec& spec) {
  return screw_is_swept(spec) ? 1e-3 : 0.0;
}

double screw_tip_diameter(const FeedZoneSpec& spec) {
  return spec.barrel.d - 2.0 * spec.screw.clearance;
}

double hopper_opening_start(const FeedZoneSpec& spec) {
  return 0.5 * (spec.barrel.filling_length - spec.hopper.opening_length);
}

double free_area(const FeedZoneSpec& d) {
  const double root = screw_root_diameter(d);
  const double annulus = std::numbers::pi / 4 * (d.barrel.d * d.barrel.d - root * root);
  const auto& g = d.barrel.grooves;
  const bool grooves_at_outlet = g.count > 0 && groove_end(d.barrel) >= d.barrel.length - 1e-9;
  return annulus * std::max(0.0, 1.0 - d.screw.flights * d.screw.flight_width / d.screw.pitch) +
         (grooves_at_outlet ? g.count * g.width * g.depth : 0.0);
}

}  // namespace designer::params
