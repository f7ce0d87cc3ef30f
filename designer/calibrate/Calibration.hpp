#pragma once
// The calibration tests of docs/calibration.md as real LIGGGHTS runs: bulk density
// (DIN EN ISO 60 cup) and the bulk compression test (40 g in a Ø45 mm cup, die to 20 kN),
// and the NLopt fit of k11 and F12 to the measured bulk curve. Each run is a case folder
// named by the hash of its inputs under the output folder; finished runs are re-used.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "designer/dem/Runner.hpp"
#include "designer/materials/Material.hpp"
#include "designer/params/Fidelity.hpp"

namespace designer::calibrate {

/// What a fidelity means for the calibration tests (one place; recorded with results).
struct Settings {
  params::Fidelity fidelity = params::Fidelity::fast;
  double vessel_scale = 1;    ///< cup diameters (and the charge, by area) relative to the standard's
  double mass_scale = 100;    ///< particle density factor: dt ∝ sqrt(mass_scale); static forces unchanged
  double die_speed = 0.1;     ///< m/s, compression die (quasi-static: kinetic energy ≪ work)
  double dt_fraction = 0.05;  ///< time step as a fraction of the contact time (1/20, docs/physics.md §4)
  int bulk_density_seeds = 3;
  int fit_evaluations = 20;  ///< NLopt budget of a fit
};

[[nodiscard]] Settings settings_for(params::Fidelity fidelity);

/// Where and how calibration runs execute.
struct Context {
  std::filesystem::path out;  ///< results/calibration/<material>/... lives here
  materials::Shape shape = materials::Shape::sphere;
  Settings settings;
  dem::RunOptions run;
  std::function<void(const std::string&)> say;  ///< progress lines for the user
};

// ---- bulk density --------------------------------------------------------------------
struct BulkDensityResult {
  std::vector<double> per_seed;  ///< kg/m³
  double mean = 0, spread = 0;   ///< kg/m³, spread = sample standard deviation
  std::vector<int> particles;    ///< in the struck cup, per seed
  std::vector<std::filesystem::path> folders;
};

/// Fills, strikes and weighs the cup for each seed. Throws core::DesignError with the
/// runner's message when a run fails.
[[nodiscard]] BulkDensityResult bulk_density(const materials::Material& material, const Context& context);

// ---- compression -----------------------------------------------------------------------
struct Curve {
  std::vector<double> travel;  ///< m, die travel from first contact with the bed
  std::vector<double> force;   ///< N, scaled to the standard's Ø45 mm cup
};

struct CompressionResult {
  Curve curve;
  double charge_mass = 0;  ///< kg, real mass poured in (standard cup: 40 g)
  double bed_height = 0;   ///< m, die height at first contact
  double wall_s = 0;
  bool reused = false;  ///< the run had finished before
  std::filesystem::path folder;
};

[[nodiscard]] CompressionResult compression(const materials::Material& material, const Context& context, int seed = 1);

/// Mean and sample standard deviation of per-seed values (spread 0 for one value).
struct MeanSpread {
  double mean = 0, spread = 0;
};
[[nodiscard]] MeanSpread mean_and_spread(const std::vector<double>& values);

/// The target bulk curve: origin → P12 → P3 of the material, sampled up to `force_max`.
[[nodiscard]] Curve target_curve(const materials::Material& material, double force_max = 20e3, int samples = 41);

/// RMS force difference between `simulated` and `target` over the target's travels, over
/// the RMS of the target force (0 = identical). Beyond its end the simulated curve is
/// continued with its last slope.
[[nodiscard]] double curve_error(const Curve& simulated, const Curve& target);

/// The bilinear curve through the origin nearest to a simulated curve in the fit's metric
/// (curve_error with the bilinear as the target).
struct Bilinear {
  materials::CurvePoint knee;     ///< where the slope changes
  double slope1 = 0, slope2 = 0;  ///< N/m below and above the knee
  /// curve_error of the simulated curve against this bilinear curve, sampled like the target
  /// (41 travels up to 20 kN): how closely a curve of this shape can match any bilinear
  /// target (any knee; with `ratio`, any knee at that slope ratio). The fit cannot do better
  /// than this floor without changing the curve's shape.
  double floor = 0;
};

/// Nearest bilinear curve to `curve` (least squares, then refined in the metric); with
/// `ratio`, slope2 is held at ratio × slope1 (the target's slope ratio) and only the knee is
/// fitted.
[[nodiscard]] Bilinear best_bilinear(const Curve& curve, std::optional<double> ratio = std::nullopt);

/// A bilinear fit sampled like the target: `samples` travels up to `force_max`.
[[nodiscard]] Curve curve_of(const Bilinear& bilinear, double force_max = 20e3, int samples = 41);

/// Slope above the knee over the slope below it: exact for the material's bilinear target,
/// of the best bilinear fit for a measured curve.
[[nodiscard]] double target_slope_ratio(const materials::Material& material, const std::optional<Curve>& measured);

/// Travel and force of the knee of a simulated curve: the knee of best_bilinear.
[[nodiscard]] materials::CurvePoint fitted_knee(const Curve& curve);

// ---- acceptance ------------------------------------------------------------------------
/// When a calibrated law is accepted (docs/calibration.md, "Acceptance"): the knee of the
/// simulated bulk curve and its force at the end of the target's stroke each within 5 % of
/// the target's, and the loose bulk density within 1 % of the estimate.
struct Tolerances {
  double knee = 0.05, end_force = 0.05, bulk_density = 0.01;
};

/// The knee of a bulk curve as it is read off a plot: where the tangent of its first stage
/// (a line through the origin fitted up to 10 % of its last force) meets the tangent of its
/// last stage (a line fitted above 75 % of it). On a bilinear curve it is the corner. On a
/// simulated curve, which stiffens smoothly, it follows the curve's two ends and not where a
/// least-squares corner happens to fall. Travel 0 when a stage has fewer than 3 points or
/// the tangents do not meet at a positive travel.
[[nodiscard]] materials::CurvePoint tangent_knee(const Curve& curve);

/// The two features of a bulk curve that the acceptance and the fit compare.
struct CurveFeatures {
  double knee_travel = 0;  ///< m, the stroke where the curve leaves its first slope (tangent_knee)
  double end_force = 0;    ///< N, at the target's end of stroke (the curve continued with its last slope)
};

/// The target's features: its knee (P12 of Table A1, or the tangent knee of a measured
/// curve) and its force at its own end of stroke.
[[nodiscard]] CurveFeatures target_features(const materials::Material& material, const std::optional<Curve>& measured);

/// A simulated curve's features, the end force taken at `target`'s last travel.
[[nodiscard]] CurveFeatures curve_features(const Curve& simulated, const Curve& target);

/// Relative deviations of a simulated curve's features from the target's.
struct FeatureDeviation {
  double knee = 0, end_force = 0;  ///< (simulated − target) / target
  /// What the fit minimises: the RMS of the two deviations.
  [[nodiscard]] double combined() const;
  [[nodiscard]] bool within(const Tolerances& t) const;
};
[[nodiscard]] FeatureDeviation feature_deviation(const CurveFeatures& simulated, const CurveFeatures& target);

/// The acceptance of a material's law: N packings pressed and the fidelity's cups filled.
struct CheckResult {
  Tolerances tolerances;
  std::vector<Curve> curves;                 ///< one per seed
  std::vector<FeatureDeviation> deviations;  ///< one per seed
  MeanSpread knee, end_force;                ///< of the deviations over the seeds
  MeanSpread rms, floor_at_target_ratio;     ///< of curve_error and the shape floor over the seeds
  BulkDensityResult bulk;
  double bulk_deviation = 0;  ///< (mean bulk density − estimate) / estimate
  [[nodiscard]] bool knee_ok() const;
  [[nodiscard]] bool end_force_ok() const;
  [[nodiscard]] bool bulk_density_ok() const;
  [[nodiscard]] bool accepted() const;
};

/// Runs the acceptance (compressions at insertion seeds 1..seeds, the bulk density at the
/// fidelity's seeds) and writes check.json under <out>/<material>/check-<shape>-<fidelity>/.
[[nodiscard]] CheckResult check(const materials::Material& material, const Context& context, int seeds,
                                const Tolerances& tolerances = {});

// ---- fit -------------------------------------------------------------------------------
/// Broyden's method for two misses (knee, end force) in two unknowns: slopes by forward steps
/// of `step` at the start, then secant updates. Each step is capped at 0.2 (the misses are far
/// from linear over decades), a step whose evaluation failed (nullopt) is halved, and a step
/// that lands worse than the best point goes back to it with half the cap (noise). It stops
/// when both misses are within `tolerance`, the steps fall below 0.002, or after `budget`
/// evaluations (x0's included), and returns the evaluation with the smallest combined miss.
struct RootSearch {
  std::vector<double> x;
  FeatureDeviation misses;
  int evaluations = 0;
  std::string stop_reason;
};
using Misses = std::function<std::optional<FeatureDeviation>(const std::vector<double>&)>;
[[nodiscard]] RootSearch solve_misses(const Misses& misses, std::vector<double> x0, const FeatureDeviation& at_x0,
                                      int budget, double tolerance, double step);

struct FitResult {
  materials::Material fitted;  ///< the input material with the fitted k11 and F12
  FeatureDeviation deviation;  ///< of the best evaluation's knee and end force
  double error = 0;            ///< curve_error (RMS over the whole curve) of the best evaluation
  int simulations = 0;         ///< compressions run by this call (re-used ones not counted)
  int evaluations = 0;         ///< evaluations of the fit in all (including re-used ones)
  std::string stop_reason;
  Curve best_curve;
  materials::CurvePoint knee;           ///< of the best simulated curve
  Bilinear shape;                       ///< best bilinear fit of the best simulated curve
  Bilinear shape_at_target_ratio;       ///< the same at the target's slope ratio
  std::filesystem::path material_file;  ///< the new material file written
};

struct FitOptions {
  std::optional<Curve> measured;  ///< target curve; default: the material's bilinear curve
  /// Also fit the ratio k12/k11 (default: fixed at Table A1's K12, as the issue asks). Table
  /// A1's K12 is the slope ratio of the bulk curve; in a granular bed the contacts pass their
  /// knee at different strokes, so the bulk curve stiffens less than each contact does.
  bool free_ratio = false;
  /// Packings pressed per evaluation (insertion seeds 1..N): the fit matches their mean, so
  /// that it does not match one packing's chance (the end force's spread over packings is
  /// about 4 %).
  int seeds = 1;
};

/// Fits k11 and F12 (e fixed) so that the simulated bulk curve's knee and end force match the
/// target's: two equations in two unknowns, solved by Broyden's method from finite-difference
/// slopes. With free_ratio the ratio joins, and NLopt BOBYQA minimises the two misses and the
/// RMS. An interrupted fit resumes: every compression is re-used from its run folder (and
/// BOBYQA replays its journal).
[[nodiscard]] FitResult fit(const materials::Material& material, const Context& context,
                            const FitOptions& options = {});

/// A measured curve from CSV (travel mm, force N; a header line is allowed).
[[nodiscard]] Curve read_curve_csv(const std::filesystem::path& path);

}  // namespace designer::calibrate
