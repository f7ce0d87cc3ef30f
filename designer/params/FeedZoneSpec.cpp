#include "designer/params/FeedZoneSpec.hpp"

#include <cmath>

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

double screw_tip_diameter(const FeedZoneSpec& spec) {
  return spec.barrel.d - 2.0 * spec.screw.clearance;
}

double hopper_opening_start(const FeedZoneSpec& spec) {
  return 0.5 * (spec.barrel.filling_length - spec.hopper.opening_length);
}

}  // namespace designer::params
