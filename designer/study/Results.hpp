#pragma once
// What the results tree says about a sweep's evaluations: each one's outcome (from its run
// folder's metrics.json, or the failure the sweep recorded), R = m_rev(regrind) /
// m_rev(virgin) per design point and polymer, evaluations.csv, and where R crosses 1.
// Everything here reads files only, so `designer status` and `designer report` work on a
// copied results folder without the engine.

#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "designer/study/Sweep.hpp"

namespace designer::study {

struct Outcome {
  std::string status = "pending";  ///< ok, not_steady, jammed, lost_atoms, failed, pending
  std::string reason;
  double m_rev_g = NAN, m_rev_ci_g = NAN;  ///< g/rev and its 95 % half-width
  double mass_flow_kg_h = NAN, eta = NAN;
  double revolutions = NAN, particles = NAN;
  double total_wall_s = NAN, engine_wall_s = NAN;
  double particle_steps = NAN;  ///< particles x steps over the run (the engine's work)
  bool ci_target_met = false;

  /// A result that stands (re-used on resume): the run finished and was analysed.
  [[nodiscard]] bool finished() const { return status == "ok" || status == "not_steady" || status == "jammed"; }
  [[nodiscard]] bool has_value() const { return status == "ok"; }
};

/// The outcome of one evaluation as the tree holds it now.
[[nodiscard]] Outcome read_outcome(const Plan& plan, const Evaluation& evaluation);

/// Records why an evaluation produced no result (failures/<id>.json); cleared on success.
void record_failure(const Plan& plan, const Evaluation& evaluation, const std::string& reason);
void clear_failure(const Plan& plan, const Evaluation& evaluation);

struct Row {
  Evaluation evaluation;
  Outcome outcome;
  double r = NAN, r_ci = NAN;  ///< R of this design point and polymer, 95 % half-width
};

/// One row per evaluation in plan order, R filled in where virgin and regrind are both ok.
[[nodiscard]] std::vector<Row> table(const Plan& plan);

/// evaluations.csv: parameters, material, status, m_rev ± CI, mass flow, eta, R ± CI, reason,
/// run folder. Deterministic (no wall times), so a resumed sweep writes the same file.
[[nodiscard]] std::string evaluations_csv(const Plan& plan, const std::vector<Row>& rows);
void write_evaluations_csv(const Plan& plan, const std::vector<Row>& rows);

/// Where R crosses 1 along axis 0 between two neighbouring evaluated points (linear
/// interpolation), with a 95 % half-width from the CIs of R at both ends.
struct Crossing {
  double x = NAN, half_width = NAN;
  std::string polymer;
  std::vector<double> other_axes;  ///< the fixed values of axes 1.. for this line
};
[[nodiscard]] std::vector<Crossing> r_crossings(const Plan& plan, const std::vector<Row>& rows);

/// Design points (per polymer) that have R, and how many of them have 1 inside R's 95 %
/// interval. When every one does, the sweep cannot tell where, or whether, R crosses 1: the
/// interpolated crossings then come from the noise, and the report says so.
struct OneWithinIntervals {
  size_t with_r = 0, containing_one = 0;
  [[nodiscard]] bool everywhere() const { return with_r >= 2 && containing_one == with_r; }
};
[[nodiscard]] OneWithinIntervals one_within_intervals(const std::vector<Row>& rows);

/// The design point whose R is closest to 1 (ties: higher virgin m_rev), if any has R.
[[nodiscard]] std::optional<size_t> best_point(const std::vector<Row>& rows);

}  // namespace designer::study
