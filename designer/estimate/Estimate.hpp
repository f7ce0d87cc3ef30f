#pragma once
// The fast analytic estimate of specific throughput (docs/estimate.md, docs/physics.md §7): the
// low-fidelity model beside every DEM result and for screening a design space in
// milliseconds. Always an estimate: its one free factor is fitted to our own DEM results.
//
//   1. Darnell–Mol plug flow in the grooved nominal section (bore D, depth H, lead t): the
//      conveying angle theta and eta = tan(theta) / (tan(theta) + tan(phi)).
//   2. The cone (our extension, no published model): the filling zone's channel offers
//      A_free(D_Z,max) / A_free(D) times the nominal section's volume per revolution; the
//      bulk must densify by that ratio to pass it all. The screw's thrust, as wall pressure
//      on the cone (force balance with wall friction), densifies it along the material's
//      compression curve (Table A1 test); the lesser of demand and what the pressure buys wins.
//   3. m_rev = factor * rho_bulk * densification * A_free(D) * t * eta.

#include <string>
#include <vector>

#include "designer/materials/Material.hpp"
#include "designer/params/FeedZoneSpec.hpp"

namespace designer::estimate {

struct Settings {
  /// Effective barrel friction of a grooved section: the groove flanks hold the plug
  /// against rotation like a wall across the motion [choice: 1.0, i.e. 45°]. A smooth bore
  /// uses the particle–wall friction.
  double groove_friction = 1.0;
  /// Pa, the axial plug pressure the screw's thrust delivers at the cone [choice: 5 MPa,
  /// inside the 0–30 MPa span of the compression test].
  double thrust_pressure = 5e6;
  /// The free factor (1 = the model as derived); fitted per material to DEM (fit_factor).
  double factor = 1.0;
};

/// The Darnell–Mol conveying angle (rad) for a channel of mean diameter D̄ in a bore D with
/// helix angle phi, barrel and screw friction, depth H and channel width W; 0 when the
/// plug cannot convey (M >= sqrt(1 + K^2): the screw's friction wins).
[[nodiscard]] double conveying_angle(double bore, double mean_diameter, double helix_angle, double f_barrel,
                                     double f_screw, double depth, double width);

/// eta = tan(theta) / (tan(theta) + tan(phi)).
[[nodiscard]] double conveying_efficiency(double theta, double helix_angle);

/// Bulk strain of the compression test at axial pressure sigma (Pa): piecewise linear
/// through the origin, the knee p12 and the top p3 of the material's Table A1 curve (40 g
/// in the Ø45 mm cup, fill height from the loose bulk density), constant beyond p3.
[[nodiscard]] double bulk_strain(const materials::Material& material, double sigma);

struct Estimate {
  double m_rev_g = 0;            ///< g/rev, the estimate
  double eta = 0;                ///< Darnell–Mol efficiency of the nominal section
  double theta_deg = 0;          ///< conveying angle
  double helix_deg = 0;          ///< helix angle at the mean channel diameter
  double f_barrel = 0;           ///< effective barrel friction used
  double demand = 1;             ///< densification the filling zone asks for, A_free(D_Z) / A_free(D)
  double available = 1;          ///< densification the cone pressure buys
  double densification = 1;      ///< min(demand, available)
  double cone_pressure_pa = 0;   ///< wall pressure on the cone
  std::string limited_by;        ///< "filling zone" (demand) or "cone pressure" (available)
  double volume_per_rev_m3 = 0;  ///< A_free(D) t eta
};

/// The estimate for one design and material. Throws core::DesignError for a design the
/// model has no meaning for (no channel).
[[nodiscard]] Estimate estimate(const params::FeedZoneSpec& design, const materials::Material& material,
                                const Settings& settings = {});

/// The free factor that fits estimates (factor 1) to DEM values in the least-squares sense
/// on relative errors, and how well it predicts each point when that point is left out.
struct Fit {
  double factor = 1;
  size_t points = 0;
  double rms_relative_error = 0;     ///< of the fitted estimate on all points
  double held_out_rms_relative = 0;  ///< leave-one-out: each point predicted without itself
  std::vector<double> held_out_prediction;
};
[[nodiscard]] Fit fit_factor(const std::vector<double>& estimates, const std::vector<double>& dem);

}  // namespace designer::estimate
