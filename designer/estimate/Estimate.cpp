#include "designer/estimate/Estimate.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "designer/core/Error.hpp"

namespace designer::estimate {
namespace {

constexpr double kPi = std::numbers::pi;
// The compression test of Table A1: 40 g in the Ø45 mm cup (docs/physics.md §5).
constexpr double kTestCharge = 0.040;    // kg
constexpr double kTestDiameter = 0.045;  // m

}  // namespace

double conveying_angle(double bore, double mean_diameter, double helix, double f_b, double f_s, double depth,
                       double width) {
  // Tadmor & Gogos §9.10, no pressure rise along the section (a grooved feed conveys
  // independently of back pressure): cos(theta) = K sin(theta) + M.
  const double grip = std::cos(helix) - f_s * std::sin(helix);
  if (grip <= 0) return 0.0;  // a helix this steep locks the plug to the screw
  const double k = (mean_diameter / bore) * (std::sin(helix) + f_s * std::cos(helix)) / grip;
  const double m = (f_s / f_b) * std::sin(helix) * (k + 1.0 / std::tan(helix)) * (1.0 + 2.0 * depth / width);
  const double c = m / std::sqrt(1.0 + k * k);
  if (c >= 1.0) return 0.0;  // no solution: the plug turns with the screw
  return std::max(0.0, std::acos(c) - std::atan(k));
}

double conveying_efficiency(double theta, double helix) {
  if (theta <= 0) return 0.0;
  return std::tan(theta) / (std::tan(theta) + std::tan(helix));
}

double bulk_strain(const materials::Material& m, double sigma) {
  const double area = kPi / 4 * kTestDiameter * kTestDiameter;
  const double height = kTestCharge / (m.bulk_density_estimate * area);
  const double s12 = m.p12.force / area, s3 = m.p3.force / area;
  const double e12 = m.p12.travel / height, e3 = m.p3.travel / height;
  if (sigma <= 0) return 0.0;
  if (sigma <= s12) return e12 * sigma / s12;
  if (sigma <= s3) return e12 + (e3 - e12) * (sigma - s12) / (s3 - s12);
  return e3;
}

Estimate estimate(const params::FeedZoneSpec& d, const materials::Material& material, const Settings& s) {
  const double bore = d.barrel.d;
  const double root = params::screw_root_diameter(d);
  const double depth = (bore - root) / 2;
  const double lead = d.screw.pitch;
  const double flights = d.screw.flights;
  if (depth <= 0 || lead <= flights * d.screw.flight_width) {
    throw core::DesignError("the analytic estimate needs a screw channel: flight depth > 0 and flight land < pitch");
  }
  Estimate e;
  const double mean = bore - depth;
  const double helix = std::atan(lead / (kPi * mean));
  const double width = (lead / flights - d.screw.flight_width) * std::cos(helix);
  const bool grooved = d.barrel.grooves.count > 0 && d.barrel.grooves.depth > 0;
  const double f_wall = material.wall.friction;
  e.f_barrel = grooved ? s.groove_friction : f_wall;
  e.helix_deg = helix * 180 / kPi;
  const double theta = conveying_angle(bore, mean, helix, e.f_barrel, f_wall, depth, width);
  e.theta_deg = theta * 180 / kPi;
  e.eta = conveying_efficiency(theta, helix);
  const double area = params::free_area(d);
  e.volume_per_rev_m3 = area * lead * e.eta;

  if (d.barrel.d_z_max > bore) {
    const double land = std::max(0.0, 1.0 - flights * d.screw.flight_width / lead);
    // A conical root (screw.filling_extra_depth_mm) deepens the channel under the filling zone.
    const double fill_root = params::screw_filling_root_diameter(d);
    const double fill_area = kPi / 4 * (d.barrel.d_z_max * d.barrel.d_z_max - fill_root * fill_root) * land;
    e.demand = fill_area / area;
    // Axial force balance on the bulk in the cone: the thrust p·A_proj meets the wall's
    // normal pressure and its friction, p_wall·A_proj·(1 + f cot(phi)); a steeper cone
    // turns more of the thrust into pressure, a shallow one loses it to friction.
    const double phi = d.barrel.phi_z;
    e.cone_pressure_pa = s.thrust_pressure * std::sin(phi) / (std::sin(phi) + f_wall * std::cos(phi));
    // A strain near 1 would be a solid block: the compression curve never gets there.
    e.available = 1.0 / (1.0 - std::min(bulk_strain(material, e.cone_pressure_pa), 0.9));
  }
  e.densification = std::min(e.demand, e.available);
  e.limited_by = e.available < e.demand ? "cone pressure" : "filling zone";
  e.m_rev_g = s.factor * material.bulk_density_estimate * e.densification * e.volume_per_rev_m3 * 1e3;
  return e;
}

Fit fit_factor(const std::vector<double>& est, const std::vector<double>& dem) {
  Fit fit;
  // Least squares on relative errors: minimise sum (c e_i / d_i - 1)^2, so that small and
  // large throughputs count alike: c = sum(e/d) / sum((e/d)^2).
  const auto solve = [&](size_t skip) {
    double num = 0, den = 0;
    for (size_t i = 0; i < est.size(); ++i) {
      if (i == skip || !(dem[i] > 0) || !(est[i] > 0)) continue;
      const double q = est[i] / dem[i];
      num += q;
      den += q * q;
    }
    return den > 0 ? num / den : NAN;
  };
  fit.factor = solve(est.size());
  double sum = 0, held = 0;
  size_t held_n = 0;
  for (size_t i = 0; i < est.size(); ++i) {
    if (!(dem[i] > 0) || !(est[i] > 0)) {
      fit.held_out_prediction.push_back(NAN);
      continue;
    }
    ++fit.points;
    sum += std::pow(fit.factor * est[i] / dem[i] - 1, 2);
    const double c = solve(i);
    fit.held_out_prediction.push_back(c * est[i]);
    if (std::isfinite(c)) held += std::pow(c * est[i] / dem[i] - 1, 2), ++held_n;
  }
  if (fit.points == 0) fit.factor = 1;
  fit.rms_relative_error = fit.points > 0 ? std::sqrt(sum / double(fit.points)) : NAN;
  fit.held_out_rms_relative = held_n > 0 ? std::sqrt(held / double(held_n)) : NAN;
  return fit;
}

}  // namespace designer::estimate
