#pragma once
// Bound-constrained minimisation with NLopt (its headers stay in Minimize.cpp). The loop
// sees only an objective callback, never DEM or geometry. Every evaluation goes to an
// append-only journal; NLopt keeps no state, so a restarted run with the same problem asks
// for the same points in the same order and gets the journal's answers back without
// re-evaluating (a resumed run follows the same path).

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace designer::optimize {

enum class Algorithm { bobyqa, cobyla, sbplx, neldermead, direct_l };

/// "bobyqa", "cobyla", "sbplx", "neldermead", "direct-l"; nullopt for anything else.
[[nodiscard]] std::optional<Algorithm> parse_algorithm(std::string_view name);
[[nodiscard]] std::string_view algorithm_name(Algorithm algorithm);

struct Problem {
  std::vector<std::string> names;  ///< one per variable, for the journal and reports
  std::vector<double> x0, lower, upper;
  std::vector<double> initial_step;  ///< empty = NLopt's default
  Algorithm algorithm = Algorithm::bobyqa;
  int max_evaluations = 30;
  double xtol_abs = 1e-3;         ///< per variable; set above the objective's noise
  std::vector<double> xtol_each;  ///< one per variable (overrides xtol_abs when given)
  double ftol_abs = 0;            ///< 0 = off
  double stop_value = -1e300;     ///< stop once f <= this (a good-enough fit)
  double failure_penalty = 1e6;   ///< objective of an evaluation that failed
  /// Names what the objective measures. The journal replays only evaluations of the same
  /// name, so a changed objective never reuses the values of an old one.
  std::string objective_name;
};

/// One evaluation: the point, the value (penalty if it failed) and a note (e.g. run folder).
struct Evaluation {
  std::vector<double> x;
  double f = 0;
  bool failed = false;
  std::string note;
  bool replayed = false;  ///< answered from the journal
};

struct Result {
  std::vector<double> x;
  double f = 0;
  std::string stop_reason;
  std::vector<Evaluation> trace;  ///< in evaluation order
};

/// What the objective returns: the value, or nullopt with a reason when it failed.
struct Outcome {
  std::optional<double> value;
  std::string note;
};
using Objective = std::function<Outcome(const std::vector<double>& x)>;

/// Minimises; `journal` (jsonl, may be empty path = none) is replayed first and appended to.
/// Exceptions from the objective (e.g. an interrupt) stop the search and are rethrown.
[[nodiscard]] Result minimize(const Objective& objective, const Problem& problem,
                              const std::filesystem::path& journal = {});

}  // namespace designer::optimize
