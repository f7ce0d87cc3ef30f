#include "designer/study/Optimize.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>

#include "designer/core/Error.hpp"
#include "designer/core/Hash.hpp"
#include "designer/core/Interrupt.hpp"
#include "designer/core/Text.hpp"
#include "designer/metrics/SteadyState.hpp"
#include "designer/study/JsonFile.hpp"
#include "designer/study/Results.hpp"

namespace designer::study {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr double kFailurePenalty = 1.0;  // a design without R scores as R = 0 or 2 would

std::string label_of(const std::vector<std::string>& names, const std::vector<double>& x) {
  std::string label;
  for (size_t i = 0; i < names.size(); ++i) {
    label += fmt::format("{}{}={}", label.empty() ? "" : ", ", names[i].substr(names[i].rfind('.') + 1),
                         core::format_number(x[i]));
  }
  return label;
}

class DemEvaluator final : public DesignEvaluator {
 public:
  DemEvaluator(SweepSetup setup, std::vector<std::string> names, jobs::Backend& backend, Say say)
      : setup_(std::move(setup)), names_(std::move(names)), backend_(backend), say_(std::move(say)) {}

  std::vector<DesignResult> evaluate(const std::vector<std::vector<double>>& designs, int seed) override {
    SweepSetup s = setup_;
    s.seed = seed;
    Plan plan = plan_header(s);
    plan.csv_file.clear();  // the optimiser writes its own trace
    for (size_t k = 0; k < designs.size(); ++k) {
      s.study.sweep.clear();
      for (size_t i = 0; i < names_.size(); ++i) s.study.sweep.push_back({names_[i], {designs[k][i]}});
      auto evaluations = plan_points(s, k, nullptr);
      for (auto& e : evaluations) plan.evaluations.push_back(std::move(e));
    }
    bool unfinished = false;
    for (const auto& e : plan.evaluations) unfinished = unfinished || !read_outcome(plan, e).finished();
    if (unfinished) (void)run_sweep(plan, backend_, say_);

    std::vector<DesignResult> out(designs.size());
    for (const auto& row : table(plan)) {
      auto& d = out[row.evaluation.point];
      d.label = row.evaluation.point_label;
      if (!row.evaluation.run_folder.empty()) d.runs.push_back(row.evaluation.run_folder.string());
      const auto& o = row.outcome;
      if (row.evaluation.form == "virgin") {
        d.m_virgin = o.m_rev_g, d.m_virgin_ci = o.m_rev_ci_g;
      } else {
        d.m_regrind = o.m_rev_g, d.m_regrind_ci = o.m_rev_ci_g;
        d.r = row.r, d.r_ci = row.r_ci;
      }
      if (!o.has_value()) {
        if (!d.reason.empty()) d.reason += "; ";
        d.reason += fmt::format("{}: {}{}", row.evaluation.material, o.status, o.reason.empty() ? "" : ": " + o.reason);
      }
    }
    for (auto& d : out) d.ok = std::isfinite(d.r) && d.reason.empty();
    return out;
  }

 private:
  SweepSetup setup_;
  std::vector<std::string> names_;
  jobs::Backend& backend_;
  Say say_;
};

// Mean and 95 % t half-width of a sample (n = 1: NaN half-width).
std::pair<double, double> mean_ci(const std::vector<double>& v) {
  if (v.empty()) return {NAN, NAN};
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
  if (v.size() < 2) return {mean, NAN};
  double ss = 0;
  for (double x : v) ss += (x - mean) * (x - mean);
  const double sd = std::sqrt(ss / double(v.size() - 1));
  return {mean, metrics::t975(int(v.size()) - 1) * sd / std::sqrt(double(v.size()))};
}

// A least-squares plane R = a + sum b_i (x_i - best_i) through the distinct evaluated designs
// near the optimum (within kLocalWindow of each range; at least n + 2 of them): the local
// slope of R, and in one dimension where the plane crosses R = 1. Half the range takes in the
// optimiser's first three designs wherever the best of them is: R is close to linear over
// that width (docs/estimate.md), and more designs average more noise.
constexpr double kLocalWindow = 0.5;
struct LocalFit {
  bool ok = false;
  double a = NAN;
  std::vector<double> b;
  size_t points = 0;
};

LocalFit local_fit(const OptimizeSettings& s, const std::vector<TracePoint>& trace, const std::vector<double>& best) {
  const size_t n = best.size();
  LocalFit fit;
  std::vector<const TracePoint*> near;
  for (const auto& t : trace) {
    if (!t.result.ok) continue;
    bool inside = true;
    for (size_t i = 0; i < n; ++i)
      inside = inside && std::abs(t.x[i] - best[i]) <= kLocalWindow * (s.upper[i] - s.lower[i]) + 1e-9;
    if (inside &&
        std::find_if(near.begin(), near.end(), [&](const TracePoint* p) { return p->x == t.x; }) == near.end())
      near.push_back(&t);
  }
  fit.points = near.size();
  if (near.size() < n + 2) return fit;
  // Normal equations, solved by Gauss–Jordan elimination with partial pivoting.
  const size_t m = n + 1;
  std::vector<std::vector<double>> a(m, std::vector<double>(m + 1, 0.0));
  for (const auto* p : near) {
    std::vector<double> row(m, 1.0);
    for (size_t i = 0; i < n; ++i) row[i + 1] = p->x[i] - best[i];
    for (size_t r = 0; r < m; ++r) {
      for (size_t c = 0; c < m; ++c) a[r][c] += row[r] * row[c];
      a[r][m] += row[r] * p->result.r;
    }
  }
  for (size_t c = 0; c < m; ++c) {
    size_t pivot = c;
    for (size_t r = c + 1; r < m; ++r)
      if (std::abs(a[r][c]) > std::abs(a[pivot][c])) pivot = r;
    if (std::abs(a[pivot][c]) < 1e-12) return fit;
    std::swap(a[c], a[pivot]);
    for (size_t r = 0; r < m; ++r) {
      if (r == c) continue;
      const double f = a[r][c] / a[c][c];
      for (size_t k = c; k <= m; ++k) a[r][k] -= f * a[c][k];
    }
  }
  fit.a = a[0][m] / a[0][0];
  for (size_t i = 0; i < n; ++i) fit.b.push_back(a[i + 1][m] / a[i + 1][i + 1]);
  fit.ok = true;
  return fit;
}

json optimize_json(const OptimizeSettings& s, const OptimizeResult& r) {
  json trace = json::array();
  for (const auto& t : r.trace) {
    trace.push_back(
        {{"x", t.x}, {"objective", t.objective}, {"replayed", t.replayed}, {"result", design_result_json(t.result)}});
  }
  json screening = json::array();
  for (const auto& [x, estimate] : r.screening) screening.push_back({{"x", x}, {"r_estimate", estimate}});
  json replicates = json::array();
  for (const auto& d : r.replicates) replicates.push_back(design_result_json(d));
  json half = json::array();
  for (double h : r.x_half_width) half.push_back(number_or_null(h));
  return {{"names", s.names},
          {"lower", s.lower},
          {"upper", s.upper},
          {"algorithm", std::string(optimize::algorithm_name(s.algorithm))},
          {"max_evaluations", s.max_evaluations},
          {"r_tolerance", s.r_tolerance},
          {"replicates_wanted", s.replicates},
          {"seed", s.seed},
          {"virgin_floor_g", s.virgin_floor_g},
          {"screen", s.screen},
          {"description", s.description},
          {"stop_reason", r.stop_reason},
          {"x_best", r.x_best},
          {"x_half_width", half},
          {"r_one_at", number_or_null(r.r_one_at)},
          {"r", number_or_null(r.r)},
          {"r_ci", number_or_null(r.r_ci)},
          {"m_virgin_g", number_or_null(r.m_virgin)},
          {"m_virgin_ci_g", number_or_null(r.m_virgin_ci)},
          {"m_regrind_g", number_or_null(r.m_regrind)},
          {"m_regrind_ci_g", number_or_null(r.m_regrind_ci)},
          {"trace", trace},
          {"screening", screening},
          {"replicates", replicates}};
}

std::string trace_csv(const OptimizeSettings& s, const OptimizeResult& r) {
  std::string csv = "evaluation";
  for (const auto& name : s.names) csv += fmt::format(",{}", name);
  csv += ",objective,R,R_ci95,m_rev_virgin_g,m_rev_virgin_ci95_g,m_rev_regrind_g,m_rev_regrind_ci95_g,status\n";
  const auto cell = [](double v) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : std::string(); };
  const auto line = [&](const std::string& what, const std::vector<double>& x, double f, const DesignResult& d) {
    csv += what;
    for (double v : x) csv += fmt::format(",{}", core::format_number(v));
    std::string status = d.ok ? "ok" : d.reason;
    std::replace(status.begin(), status.end(), ',', ';');
    std::replace(status.begin(), status.end(), '\n', ' ');
    csv += fmt::format(",{},{},{},{},{},{},{},{}\n", cell(f), cell(d.r), cell(d.r_ci), cell(d.m_virgin),
                       cell(d.m_virgin_ci), cell(d.m_regrind), cell(d.m_regrind_ci), status);
  };
  for (size_t i = 0; i < r.trace.size(); ++i)
    line(std::to_string(i + 1), r.trace[i].x, r.trace[i].objective, r.trace[i].result);
  for (size_t i = 0; i < r.replicates.size(); ++i) {
    line(fmt::format("replicate {}", i + 1), r.x_best, objective_of(r.replicates[i], s.virgin_floor_g),
         r.replicates[i]);
  }
  return csv;
}

}  // namespace

json design_result_json(const DesignResult& d) {
  return {{"ok", d.ok},
          {"reason", d.reason},
          {"label", d.label},
          {"r", number_or_null(d.r)},
          {"r_ci", number_or_null(d.r_ci)},
          {"m_virgin_g", number_or_null(d.m_virgin)},
          {"m_virgin_ci_g", number_or_null(d.m_virgin_ci)},
          {"m_regrind_g", number_or_null(d.m_regrind)},
          {"m_regrind_ci_g", number_or_null(d.m_regrind_ci)},
          {"runs", d.runs}};
}

DesignResult design_result_from(const json& j) {
  DesignResult d;
  d.ok = j.value("ok", false);
  d.reason = j.value("reason", "");
  d.label = j.value("label", "");
  d.r = json_number(j, "r");
  d.r_ci = json_number(j, "r_ci");
  d.m_virgin = json_number(j, "m_virgin_g");
  d.m_virgin_ci = json_number(j, "m_virgin_ci_g");
  d.m_regrind = json_number(j, "m_regrind_g");
  d.m_regrind_ci = json_number(j, "m_regrind_ci_g");
  if (j.contains("runs")) d.runs = j.at("runs").get<std::vector<std::string>>();
  return d;
}

std::unique_ptr<DesignEvaluator> dem_evaluator(const SweepSetup& setup, std::vector<std::string> names,
                                               jobs::Backend& backend, const Say& say) {
  return std::make_unique<DemEvaluator>(setup, std::move(names), backend, say);
}

double objective_of(const DesignResult& d, double floor) {
  if (!d.ok) return kFailurePenalty;
  double f = (d.r - 1) * (d.r - 1);
  // Below the floor the virgin throughput costs as much as R missing 1 by the same fraction.
  if (floor > 0 && d.m_virgin < floor) f += std::pow((floor - d.m_virgin) / floor, 2);
  return f;
}

std::vector<double> round_design(const OptimizeSettings& s, const std::vector<double>& x) {
  std::vector<double> out(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    const double step = i < s.resolution.size() && s.resolution[i] > 0 ? s.resolution[i] : 0.01;
    // Rounded in decimal text, so that 7.5 stays 7.5 and equals the sweep's grid value.
    double v = std::round(std::clamp(x[i], s.lower[i], s.upper[i]) / step) * step;
    v = std::stod(fmt::format("{:.10g}", v));
    out[i] = std::clamp(v, s.lower[i], s.upper[i]);
  }
  return out;
}

OptimizeResult optimize_design(const OptimizeSettings& s, DesignEvaluator& evaluator, const fs::path& out,
                               const Say& say) {
  const size_t n = s.names.size();
  if (n == 0 || s.lower.size() != n || s.upper.size() != n) {
    throw std::invalid_argument("optimize_design: names, lower and upper must have the same, non-zero size");
  }
  OptimizeResult result;
  result.names = s.names;
  result.lower = s.lower;
  result.upper = s.upper;
  result.algorithm = std::string(optimize::algorithm_name(s.algorithm));
  result.description = s.description;
  result.seed = s.seed;
  const json identity = {{"names", s.names},
                         {"lower", s.lower},
                         {"upper", s.upper},
                         {"x0", s.x0},
                         {"resolution", s.resolution},
                         {"algorithm", std::string(optimize::algorithm_name(s.algorithm))},
                         {"max_evaluations", s.max_evaluations},
                         {"r_tolerance", s.r_tolerance},
                         {"xtol_fraction", s.xtol_fraction},
                         {"seed", s.seed},
                         {"virgin_floor_g", s.virgin_floor_g},
                         {"screen", s.screen},
                         {"description", s.description},
                         {"context", core::content_hash(s.context)}};
  result.folder = out / "optimize" / core::content_hash(identity.dump()).substr(0, 12);
  fs::create_directories(result.folder);
  core::write_file_atomic(result.folder / "settings.json", identity.dump(2) + "\n");

  optimize::Problem problem;
  problem.names = s.names;
  problem.lower = s.lower;
  problem.upper = s.upper;
  problem.algorithm = s.algorithm;
  problem.max_evaluations = s.max_evaluations;
  problem.failure_penalty = kFailurePenalty;
  problem.stop_value = s.r_tolerance * s.r_tolerance;
  problem.x0 = s.x0;
  if (problem.x0.empty()) {
    for (size_t i = 0; i < n; ++i) problem.x0.push_back((s.lower[i] + s.upper[i]) / 2);
  }
  for (size_t i = 0; i < n; ++i) problem.initial_step.push_back((s.upper[i] - s.lower[i]) / 4);

  // Screening: the analytic model is searched globally first (milliseconds per design), and
  // the DEM search starts at its answer with smaller steps.
  // The start it found is kept in the run's folder: a restart must begin where the journal did,
  // even if the estimate's fit has changed since (a sweep added points).
  const json saved_start = read_json(result.folder / "start.json");
  if (s.screen && !saved_start.is_null() && saved_start.contains("x0")) {
    problem.x0 = saved_start.at("x0").get<std::vector<double>>();
    for (auto& step : problem.initial_step) step /= 2;
    for (const auto& p : saved_start.value("screening", json::array())) {
      result.screening.push_back({p.at("x").get<std::vector<double>>(), json_number(p, "r_estimate")});
    }
    if (say) say(fmt::format("screening: the start of this run, {}", label_of(s.names, problem.x0)));
  } else if (s.screen && s.analytic_r) {
    optimize::Problem screen = problem;
    screen.algorithm = optimize::Algorithm::direct_l;
    screen.max_evaluations = 200;
    screen.initial_step.clear();
    screen.stop_value = -1;
    const auto found = optimize::minimize(
        [&](const std::vector<double>& x) -> optimize::Outcome {
          const double r = s.analytic_r(round_design(s, x));
          result.screening.push_back({round_design(s, x), r});
          if (!std::isfinite(r)) return {std::nullopt, "no estimate"};
          return {(r - 1) * (r - 1), ""};
        },
        screen);
    problem.x0 = round_design(s, found.x);
    for (auto& step : problem.initial_step) step /= 2;
    json screening = json::array();
    for (const auto& [x, r] : result.screening) screening.push_back({{"x", x}, {"r_estimate", r}});
    core::write_file_atomic(result.folder / "start.json",
                            json{{"x0", problem.x0}, {"screening", screening}}.dump() + "\n");
    if (say)
      say(fmt::format("screening with the analytic model: {} estimates, start at {}", result.screening.size(),
                      label_of(s.names, problem.x0)));
  }

  for (size_t i = 0; i < n; ++i) problem.xtol_each.push_back(s.xtol_fraction * (s.upper[i] - s.lower[i]));

  // Designs already evaluated, by rounded x: from the journal (a resumed run answers a design
  // NLopt asks for again as the uninterrupted run did) and from this run.
  std::map<std::vector<double>, DesignResult> results;
  {
    std::ifstream journal(result.folder / "journal.jsonl");
    std::string line;
    while (std::getline(journal, line)) {
      const json j = json::parse(line, nullptr, false);
      if (j.is_discarded() || !j.contains("x") || !j.contains("note")) continue;
      const json note = json::parse(j.at("note").get<std::string>(), nullptr, false);
      if (note.is_object()) results[round_design(s, j.at("x").get<std::vector<double>>())] = design_result_from(note);
    }
  }
  const optimize::Objective objective = [&](const std::vector<double>& raw) -> optimize::Outcome {
    const auto x = round_design(s, raw);
    DesignResult d;
    if (const auto known = results.find(x); known != results.end()) {
      d = known->second;  // rounding made NLopt's new point an old design
    } else {
      if (say) say(fmt::format("optimizer: evaluating {}", label_of(s.names, x)));
      d = evaluator.evaluate({x}, s.seed).at(0);
      results[x] = d;
    }
    if (say) {
      say(d.ok ? fmt::format("  R = {:.3f} ± {:.3f}, m_rev virgin {:.3f} g/rev, regrind {:.3f} g/rev", d.r, d.r_ci,
                             d.m_virgin, d.m_regrind)
               : "  no value (" + d.reason + "): scored as a failure");
    }
    const double f = objective_of(d, s.virgin_floor_g);
    // The journal's note carries the whole result, so a restart rebuilds the trace from it.
    optimize::Outcome outcome{f, design_result_json(d).dump()};
    if (!d.ok) outcome.value.reset();
    return outcome;
  };
  const auto found = optimize::minimize(objective, problem, result.folder / "journal.jsonl");
  result.stop_reason = found.stop_reason;
  for (const auto& e : found.trace) {
    TracePoint t;
    t.x = round_design(s, e.x);
    t.objective = e.f;
    t.replayed = e.replayed;
    const json note = json::parse(e.note, nullptr, false);
    t.result = note.is_object() ? design_result_from(note) : DesignResult{};
    if (!note.is_object()) t.result.reason = "no record";
    result.trace.push_back(std::move(t));
  }
  size_t replayed = 0;
  for (const auto& t : result.trace) replayed += t.replayed ? 1 : 0;
  if (say) {
    say(fmt::format("search: {} evaluations ({} replayed from the journal), {}", result.trace.size(), replayed,
                    result.stop_reason));
  }

  // The best design, re-evaluated with more seeds before it is reported.
  const TracePoint* best = nullptr;
  for (const auto& t : result.trace) {
    if (t.result.ok && (best == nullptr || t.objective < best->objective)) best = &t;
  }
  if (best == nullptr) {
    result.x_best = round_design(s, found.x);
  } else {
    result.x_best = best->x;
    result.replicates.push_back(best->result);
    if (s.replicates > 1) {
      if (say)
        say(fmt::format("replicates of {}: seeds {}..{}", label_of(s.names, best->x), s.seed + 1,
                        s.seed + s.replicates - 1));
      for (int k = 1; k < s.replicates; ++k) {
        if (core::interrupted()) throw core::Interrupted{};
        result.replicates.push_back(evaluator.evaluate({best->x}, s.seed + k).at(0));
      }
    }
    std::vector<double> r, v, g;
    for (const auto& d : result.replicates) {
      if (!d.ok) continue;
      r.push_back(d.r), v.push_back(d.m_virgin), g.push_back(d.m_regrind);
    }
    std::tie(result.r, result.r_ci) = mean_ci(r);
    std::tie(result.m_virgin, result.m_virgin_ci) = mean_ci(v);
    std::tie(result.m_regrind, result.m_regrind_ci) = mean_ci(g);
    if (r.size() == 1) {  // one seed only: the run's own interval
      result.r_ci = best->result.r_ci, result.m_virgin_ci = best->result.m_virgin_ci;
      result.m_regrind_ci = best->result.m_regrind_ci;
    }
  }
  // Uncertainty of the optimum from R's interval and the local slope; in one dimension also
  // where the local line crosses R = 1, which averages the noise of several designs.
  const auto fit = local_fit(s, result.trace, result.x_best);
  result.x_half_width.assign(n, NAN);
  if (fit.ok) {
    for (size_t i = 0; i < n; ++i) {
      if (std::abs(fit.b[i]) > 1e-12 && std::isfinite(result.r_ci))
        result.x_half_width[i] = result.r_ci / std::abs(fit.b[i]);
    }
    if (n == 1 && std::abs(fit.b[0]) > 1e-12) {
      const double x = result.x_best[0] + (1 - fit.a) / fit.b[0];
      if (x >= s.lower[0] && x <= s.upper[0]) result.r_one_at = x;
    }
  }

  core::write_file_atomic(result.folder / "result.json", optimize_json(s, result).dump(2) + "\n");
  core::write_file_atomic(result.folder / "trace.csv", trace_csv(s, result));
  core::write_file_atomic(out / "optimize" / "latest.json",
                          json{{"folder", result.folder.filename().string()}}.dump() + "\n");
  return result;
}

OptimizeResult load_optimize_result(const fs::path& out) {
  const json latest = read_json(out / "optimize" / "latest.json");
  if (latest.is_null() || !latest.contains("folder")) {
    throw core::InputError(out.string(), "has no optimize result (run designer optimize first)");
  }
  const fs::path folder = out / "optimize" / latest.at("folder").get<std::string>();
  const json j = read_json(folder / "result.json");
  if (j.is_null()) throw core::InputError((folder / "result.json").string(), "is missing or damaged");
  OptimizeResult r;
  r.folder = folder;
  r.stop_reason = j.value("stop_reason", "");
  r.names = j.at("names").get<std::vector<std::string>>();
  r.lower = j.at("lower").get<std::vector<double>>();
  r.upper = j.at("upper").get<std::vector<double>>();
  r.algorithm = j.value("algorithm", "");
  r.seed = j.value("seed", 1);
  r.description = j.value("description", "");
  r.x_best = j.at("x_best").get<std::vector<double>>();
  for (const auto& h : j.at("x_half_width")) r.x_half_width.push_back(h.is_number() ? h.get<double>() : NAN);
  r.r = json_number(j, "r"), r.r_ci = json_number(j, "r_ci");
  r.r_one_at = json_number(j, "r_one_at");
  r.m_virgin = json_number(j, "m_virgin_g"), r.m_virgin_ci = json_number(j, "m_virgin_ci_g");
  r.m_regrind = json_number(j, "m_regrind_g"), r.m_regrind_ci = json_number(j, "m_regrind_ci_g");
  for (const auto& t : j.at("trace")) {
    TracePoint p;
    p.x = t.at("x").get<std::vector<double>>();
    p.objective = t.at("objective");
    p.replayed = t.value("replayed", false);
    p.result = design_result_from(t.at("result"));
    r.trace.push_back(std::move(p));
  }
  for (const auto& x : j.at("screening"))
    r.screening.push_back({x.at("x").get<std::vector<double>>(), json_number(x, "r_estimate")});
  for (const auto& d : j.at("replicates")) r.replicates.push_back(design_result_from(d));
  return r;
}

}  // namespace designer::study
