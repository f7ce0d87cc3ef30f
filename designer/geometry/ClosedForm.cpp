#include "designer/geometry/ClosedForm.hpp"

#include <array>
#include <cmath>
#include <numbers>
#include <vector>

namespace designer::geometry {
namespace {

using std::numbers::pi;

// Gauss–Legendre nodes and weights on [-1, 1], 8 points: exact for polynomials of degree
// 15; the groove integrand over the cone is smooth, so this is accurate to ~1e-12.
constexpr std::array<double, 8> kNodes{-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                                       -0.1834346424956498, 0.1834346424956498,  0.5255324099163290,
                                       0.7966664774136267,  0.9602898564975363};
constexpr std::array<double, 8> kWeights{0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
                                         0.3626837833783620, 0.3626837833783620, 0.3137066458778873,
                                         0.2223810344533745, 0.1012285362903763};

// The throat box |x| < W/2, 0 < y < R_o over the opening length, outside the filling
// cylinder. `within_tube`: only the part inside the tube's outer cylinder (for the barrel
// part); otherwise all of it up to y = R_o (for the bore).
double throat_volume(const params::FeedZoneSpec& spec, bool within_tube) {
  const double a = spec.hopper.opening_width / 2;
  const double r_fill = spec.barrel.d_z_max / 2;
  const double r_outer = params::barrel_outer_diameter(spec.barrel) / 2;
  const double outer = within_tube ? strip_area(r_outer, a) : 2 * a * r_outer;
  return spec.hopper.opening_length * (outer - strip_area(r_fill, a));
}

}  // namespace

double strip_area(double rho, double a) {
  return a * std::sqrt(rho * rho - a * a) + rho * rho * std::asin(a / rho);
}

double bore_volume(const params::FeedZoneSpec& spec) {
  const auto& barrel = spec.barrel;
  const double r_fill = barrel.d_z_max / 2, r = barrel.d / 2;
  const double l_cone = params::cone_length(barrel);
  const double l_nominal = barrel.length - barrel.filling_length - l_cone;
  double volume = pi * r_fill * r_fill * barrel.filling_length +
                  pi * l_cone * (r_fill * r_fill + r_fill * r + r * r) / 3 + pi * r * r * l_nominal;

  const auto& grooves = barrel.grooves;
  if (grooves.count > 0) {
    const double a = grooves.width / 2, h = grooves.depth;
    const auto section = [&](double radius) { return strip_area(radius + h, a) - strip_area(radius, a); };
    double in_cone = 0;
    for (size_t i = 0; i < kNodes.size(); ++i) {
      const double t = 0.5 * (kNodes[i] + 1);  // 0..1 along the cone
      in_cone += 0.5 * kWeights[i] * section(r_fill + (r - r_fill) * t);
    }
    volume += grooves.count * (in_cone * l_cone + section(r) * grooves.length_beyond_cone);
  }
  return volume + throat_volume(spec, false);
}

double screw_volume(const params::FeedZoneSpec& spec) {
  const auto& screw = spec.screw;
  const double r_root = params::screw_root_diameter(spec) / 2, r_tip = params::screw_tip_diameter(spec) / 2;
  if (params::screw_is_swept(spec)) {
    const double turns = (screw.length - 2 * params::screw_flight_end_gap(spec) - screw.flight_width) / screw.pitch;
    return pi * r_root * r_root * screw.length +
           screw.flights * pi * turns * screw.flight_width * (r_tip * r_tip - r_root * r_root);
  }
  // The root of revolution: frusta between the kinks of a conical root (one cylinder without).
  std::vector<double> z = {0.0};
  for (double kink : params::screw_root_kinks(spec)) z.push_back(kink);
  z.push_back(screw.length);
  double root = 0;
  for (size_t i = 0; i + 1 < z.size(); ++i) {
    const double a = params::screw_root_diameter_at(spec, z[i]) / 2;
    const double b = params::screw_root_diameter_at(spec, z[i + 1]) / 2;
    root += pi * (z[i + 1] - z[i]) * (a * a + a * b + b * b) / 3;
  }
  return root + screw.flights * screw.flight_width / screw.pitch * (pi * r_tip * r_tip * screw.length - root);
}

double barrel_part_volume(const params::FeedZoneSpec& spec) {
  const double r_outer = params::barrel_outer_diameter(spec.barrel) / 2;
  const double tube = pi * r_outer * r_outer * spec.barrel.length;
  const double bore_inside_tube = bore_volume(spec) - throat_volume(spec, false) + throat_volume(spec, true);
  return tube - bore_inside_tube;
}

}  // namespace designer::geometry
