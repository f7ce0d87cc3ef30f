#include "designer/optimize/Minimize.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <nlopt.hpp>
#include <stdexcept>

namespace designer::optimize {
namespace {

using nlohmann::json;

nlopt::algorithm to_nlopt(Algorithm algorithm) {
  switch (algorithm) {
    case Algorithm::bobyqa:
      return nlopt::LN_BOBYQA;
    case Algorithm::cobyla:
      return nlopt::LN_COBYLA;
    case Algorithm::sbplx:
      return nlopt::LN_SBPLX;
    case Algorithm::neldermead:
      return nlopt::LN_NELDERMEAD;
    case Algorithm::direct_l:
      return nlopt::GN_DIRECT_L;
  }
  return nlopt::LN_BOBYQA;
}

std::vector<Evaluation> read_journal(const std::filesystem::path& path, const std::string& objective_name) {
  std::vector<Evaluation> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    const auto j = json::parse(line, nullptr, false);
    // A line cut short by a kill is not an evaluation: it is simply done again.
    if (j.is_discarded() || !j.contains("x") || !j.contains("f")) continue;
    if (j.value("objective", std::string()) != objective_name) continue;
    Evaluation e;
    e.x = j.at("x").get<std::vector<double>>();
    e.f = j.at("f").get<double>();
    e.failed = j.value("failed", false);
    e.note = j.value("note", "");
    out.push_back(std::move(e));
  }
  return out;
}

void append_journal(const std::filesystem::path& path, const Problem& problem, const Evaluation& e) {
  if (path.empty()) return;
  json j = {{"x", e.x}, {"f", e.f}, {"failed", e.failed}, {"note", e.note}};
  json named = json::object();
  for (size_t i = 0; i < problem.names.size() && i < e.x.size(); ++i) named[problem.names[i]] = e.x[i];
  j["variables"] = named;
  if (!problem.objective_name.empty()) j["objective"] = problem.objective_name;
  // A line cut short by a kill must not swallow this one: start on a fresh line.
  bool cut = false;
  {
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (in && in.tellg() > 0) {
      in.seekg(-1, std::ios::end);
      cut = in.get() != '\n';
    }
  }
  std::ofstream out(path, std::ios::app);
  if (cut) out << "\n";
  out << j.dump() << "\n";
  out.flush();
  if (!out) throw std::runtime_error(fmt::format("{}: cannot append to the optimiser journal", path.string()));
}

struct State {
  const Objective* objective;
  const Problem* problem;
  std::filesystem::path journal;
  std::vector<Evaluation> replay;
  size_t next_replay = 0;
  std::vector<Evaluation> trace;
  std::exception_ptr error;
};

double evaluate(unsigned n, const double* x, double* /*grad*/, void* data) {
  auto& s = *static_cast<State*>(data);
  Evaluation e;
  e.x.assign(x, x + n);
  // Replay: the same deterministic algorithm asks for the same points in the same order.
  if (s.next_replay < s.replay.size() && s.replay[s.next_replay].x == e.x) {
    e = s.replay[s.next_replay++];
    e.replayed = true;
    s.trace.push_back(e);
    return e.f;
  }
  s.next_replay = s.replay.size();  // the path diverged (changed settings): no more replay
  try {
    const Outcome outcome = (*s.objective)(e.x);
    e.failed = !outcome.value || !std::isfinite(*outcome.value);
    e.f = e.failed ? s.problem->failure_penalty : *outcome.value;
    e.note = outcome.note;
    append_journal(s.journal, *s.problem, e);
  } catch (...) {
    s.error = std::current_exception();
    throw nlopt::forced_stop();
  }
  s.trace.push_back(e);
  return e.f;
}

std::string describe(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
      return "converged";
    case nlopt::STOPVAL_REACHED:
      return "objective reached the target value";
    case nlopt::FTOL_REACHED:
      return "objective changes below ftol";
    case nlopt::XTOL_REACHED:
      return "steps below xtol";
    case nlopt::MAXEVAL_REACHED:
      return "evaluation budget used up";
    case nlopt::MAXTIME_REACHED:
      return "time budget used up";
    default:
      return fmt::format("NLopt result {}", static_cast<int>(r));
  }
}

}  // namespace

std::optional<Algorithm> parse_algorithm(std::string_view name) {
  for (auto a : {Algorithm::bobyqa, Algorithm::cobyla, Algorithm::sbplx, Algorithm::neldermead, Algorithm::direct_l}) {
    if (algorithm_name(a) == name) return a;
  }
  return std::nullopt;
}

std::string_view algorithm_name(Algorithm algorithm) {
  switch (algorithm) {
    case Algorithm::bobyqa:
      return "bobyqa";
    case Algorithm::cobyla:
      return "cobyla";
    case Algorithm::sbplx:
      return "sbplx";
    case Algorithm::neldermead:
      return "neldermead";
    case Algorithm::direct_l:
      return "direct-l";
  }
  return "bobyqa";
}

Result minimize(const Objective& objective, const Problem& problem, const std::filesystem::path& journal) {
  const unsigned n = static_cast<unsigned>(problem.x0.size());
  if (n == 0 || problem.lower.size() != n || problem.upper.size() != n) {
    throw std::invalid_argument("minimize: x0, lower and upper must have the same, non-zero size");
  }
  State state{&objective, &problem, journal, {}, 0, {}, nullptr};
  if (!journal.empty()) state.replay = read_journal(journal, problem.objective_name);

  nlopt::opt opt(to_nlopt(problem.algorithm), n);
  opt.set_lower_bounds(problem.lower);
  opt.set_upper_bounds(problem.upper);
  opt.set_min_objective(evaluate, &state);
  opt.set_maxeval(problem.max_evaluations);
  if (problem.xtol_each.size() == n) {
    opt.set_xtol_abs(problem.xtol_each);
  } else {
    opt.set_xtol_abs(problem.xtol_abs);
  }
  if (problem.ftol_abs > 0) opt.set_ftol_abs(problem.ftol_abs);
  opt.set_stopval(problem.stop_value);
  if (!problem.initial_step.empty()) opt.set_initial_step(problem.initial_step);

  std::vector<double> x = problem.x0;
  for (unsigned i = 0; i < n; ++i) x[i] = std::clamp(x[i], problem.lower[i], problem.upper[i]);
  double f = std::numeric_limits<double>::infinity();
  Result result;
  try {
    result.stop_reason = describe(opt.optimize(x, f));
  } catch (const nlopt::forced_stop&) {
    if (state.error) std::rethrow_exception(state.error);
    result.stop_reason = "stopped";
  } catch (const nlopt::roundoff_limited&) {
    result.stop_reason = "limited by round-off (noise in the objective)";
  }
  if (state.error) std::rethrow_exception(state.error);
  result.trace = std::move(state.trace);
  // NLopt's x is its best point; take it from the trace so that f and x belong together.
  const Evaluation* best = nullptr;
  for (const auto& e : result.trace) {
    if (best == nullptr || e.f < best->f) best = &e;
  }
  if (best != nullptr) {
    result.x = best->x;
    result.f = best->f;
  } else {
    result.x = x;
    result.f = f;
  }
  return result;
}

}  // namespace designer::optimize
