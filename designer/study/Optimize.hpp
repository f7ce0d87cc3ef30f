#pragma once
// designer optimize: NLopt searches the varied parameters for the design whose regrind
// conveys as much per revolution as virgin (R = 1), through the same cached evaluations as
// the sweep (docs/optimize.md).
//
//   objective(x) = (R(x) - 1)^2  [+ a penalty below the virgin floor]
//   - each x is rounded to the parameters' resolution, so that a design the sweep already
//     ran (and every restart) hits the cache;
//   - a failed design (no value for either material) scores 1, as bad as R = 0 or 2, and
//     the search goes on;
//   - the search stops once |R - 1| <= r_tolerance (set to the DEM's noise), its steps fall
//     below xtol, or the budget is used up;
//   - the best design is then re-evaluated with more seeds (replicates), and R is reported
//     as their mean with a t-interval;
//   - every evaluation goes to a journal (optimize::minimize); a restarted run replays it
//     and continues where it stopped.

#include <cmath>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "designer/optimize/Minimize.hpp"
#include "designer/study/Sweep.hpp"

namespace designer::study {

/// One design's value for the optimiser.
struct DesignResult {
  bool ok = false;
  std::string reason;  ///< why there is no value
  double r = NAN, r_ci = NAN;
  double m_virgin = NAN, m_virgin_ci = NAN, m_regrind = NAN, m_regrind_ci = NAN;
  std::vector<std::string> runs;  ///< the run folders (relative to the results folder)
  std::string label;              ///< "phi_z_deg=7.43"
};

/// Evaluates designs, each given by the values of the varied parameters in their file units.
class DesignEvaluator {
 public:
  virtual ~DesignEvaluator() = default;
  /// All designs of the batch at once where the backend allows (and each design's materials
  /// concurrently); one result per design, in order.
  virtual std::vector<DesignResult> evaluate(const std::vector<std::vector<double>>& designs, int seed) = 0;
};

/// DEM: each design becomes points/<hash>.toml and `designer simulate` jobs for the setup's
/// virgin and regrind material; finished evaluations in the results tree (from a sweep or an
/// earlier optimize) are read back instead of run. `names` are the varied parameter keys.
[[nodiscard]] std::unique_ptr<DesignEvaluator> dem_evaluator(const SweepSetup& setup, std::vector<std::string> names,
                                                             jobs::Backend& backend, const Say& say);

struct OptimizeSettings {
  std::vector<std::string> names;  ///< parameter keys, one per variable
  std::vector<double> lower, upper;
  std::vector<double> x0;          ///< empty: the middle of the bounds
  std::vector<double> resolution;  ///< per variable; empty: 0.01 (1 for counts is the caller's)
  optimize::Algorithm algorithm = optimize::Algorithm::bobyqa;
  int max_evaluations = 30;
  double r_tolerance = 0.02;    ///< stop once |R - 1| <= this
  double xtol_fraction = 0.02;  ///< of each variable's range
  int replicates = 3;           ///< seeds of the final design (seed, seed + 1, ...)
  int seed = 1;
  double virgin_floor_g = 0;  ///< m_rev(virgin) below this is penalised (0: off)
  /// Low-fidelity R(x) for screening (--screen analytic) and the report's surface; may be empty.
  std::function<double(const std::vector<double>&)> analytic_r;
  bool screen = false;      ///< search the analytic model first and start the DEM there
  std::string description;  ///< fidelity, shape, materials...: shown in reports
  /// Everything else that makes an evaluation (the base design, the material files, the case
  /// settings), as text: part of the run's identity, so that other inputs never replay this
  /// run's journal.
  std::string context;
};

struct TracePoint {
  std::vector<double> x;  ///< as evaluated (rounded)
  double objective = 0;
  bool replayed = false;  ///< answered from the journal
  DesignResult result;
};

struct OptimizeResult {
  std::filesystem::path folder;    ///< optimize/<hash>/
  std::vector<std::string> names;  ///< as in the settings
  std::vector<double> lower, upper;
  std::string algorithm, description;
  int seed = 1;  ///< of the search; replicate k used seed + k
  std::vector<TracePoint> trace;
  std::vector<std::pair<std::vector<double>, double>> screening;  ///< x, R estimate
  std::string stop_reason;
  std::vector<double> x_best;
  std::vector<double> x_half_width;  ///< from R's interval and the local slope; NaN: not estimated
  /// One parameter: where a line through the designs near the optimum crosses R = 1 (it
  /// averages their noise); NaN if it does not within the bounds or there are too few.
  double r_one_at = NAN;
  std::vector<DesignResult> replicates;
  double r = NAN, r_ci = NAN;  ///< mean of the replicates, 95 % t-interval
  double m_virgin = NAN, m_virgin_ci = NAN, m_regrind = NAN, m_regrind_ci = NAN;
};

/// A design result as JSON (NaN as null) and back: result.json, the report's inputs.
[[nodiscard]] nlohmann::json design_result_json(const DesignResult& d);
[[nodiscard]] DesignResult design_result_from(const nlohmann::json& j);

/// The objective of one design result (documented in docs/optimize.md).
[[nodiscard]] double objective_of(const DesignResult& result, double virgin_floor_g);

/// x rounded to the resolution, clamped to the bounds.
[[nodiscard]] std::vector<double> round_design(const OptimizeSettings& settings, const std::vector<double>& x);

/// Runs the search in `out`/optimize/<hash of the settings>/ (journal.jsonl, result.json,
/// trace.csv). Throws core::Interrupted when stopped; the journal keeps what finished.
[[nodiscard]] OptimizeResult optimize_design(const OptimizeSettings& settings, DesignEvaluator& evaluator,
                                             const std::filesystem::path& out, const Say& say);

/// The result of the last optimize run in `out` (optimize/latest.json -> result.json).
[[nodiscard]] OptimizeResult load_optimize_result(const std::filesystem::path& out);

}  // namespace designer::study
