// The NLopt loop on closed-form objectives: it converges, failures get the penalty without
// stopping it, and a resumed run replays its journal along the same path.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "designer/optimize/Minimize.hpp"

namespace designer::optimize {
namespace {

namespace fs = std::filesystem;

Problem quadratic_problem(Algorithm algorithm) {
  Problem p;
  p.names = {"a", "b"};
  p.x0 = {0.0, 0.0};
  p.lower = {-5, -5};
  p.upper = {5, 5};
  p.initial_step = {0.5, 0.5};
  p.algorithm = algorithm;
  p.max_evaluations = 200;
  p.xtol_abs = 1e-6;
  return p;
}

Outcome bowl(const std::vector<double>& x) {
  return {std::pow(x[0] - 1.5, 2) + 2 * std::pow(x[1] + 0.5, 2), ""};
}

TEST(Optimize, LocalAlgorithmsFindTheMinimumOfABowl) {
  for (auto a : {Algorithm::bobyqa, Algorithm::cobyla, Algorithm::sbplx, Algorithm::neldermead}) {
    const auto r = minimize(bowl, quadratic_problem(a));
    EXPECT_NEAR(r.x[0], 1.5, 1e-3) << algorithm_name(a);
    EXPECT_NEAR(r.x[1], -0.5, 1e-3) << algorithm_name(a);
    EXPECT_FALSE(r.trace.empty());
  }
}

TEST(Optimize, NoisyObjectiveStillLandsWithinTheNoiseScale) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1e-3);
  auto p = quadratic_problem(Algorithm::bobyqa);
  p.xtol_abs = 1e-2;  // above the noise, as the DEM loop sets it
  const auto r = minimize(
      [&](const std::vector<double>& x) {
        return Outcome{bowl(x).value.value() + noise(rng), ""};
      },
      p);
  EXPECT_NEAR(r.x[0], 1.5, 0.1);
  EXPECT_NEAR(r.x[1], -0.5, 0.1);
}

TEST(Optimize, FailedEvaluationsGetThePenaltyAndTheSearchGoesOn) {
  auto p = quadratic_problem(Algorithm::sbplx);
  p.failure_penalty = 100;
  int failures = 0;
  const auto r = minimize(
      [&](const std::vector<double>& x) -> Outcome {
        if (x[0] < 0.5) {  // a region where "the simulation crashes"
          ++failures;
          return {std::nullopt, "crashed"};
        }
        return bowl(x);
      },
      p);
  EXPECT_GT(failures, 0);
  EXPECT_NEAR(r.x[0], 1.5, 1e-2);
  bool penalised = false;
  for (const auto& e : r.trace) penalised = penalised || (e.failed && e.f == 100);
  EXPECT_TRUE(penalised);
}

TEST(Optimize, ResumedRunReplaysTheJournalAndFollowsTheSamePath) {
  const fs::path journal = fs::temp_directory_path() / ("designer-journal-" + std::to_string(::getpid()) + ".jsonl");
  fs::remove(journal);
  auto p = quadratic_problem(Algorithm::bobyqa);
  p.max_evaluations = 40;

  // First run, "killed" after 7 evaluations (the objective throws, as an interrupt does).
  int calls = 0;
  struct Killed {};
  EXPECT_THROW((void)minimize(
                   [&](const std::vector<double>& x) {
                     if (++calls > 7) throw Killed{};
                     return bowl(x);
                   },
                   p, journal),
               Killed);
  // A half-written last line (a kill mid-write) is ignored.
  std::ofstream(journal, std::ios::app) << "{\"x\": [0.1,";

  int resumed_calls = 0;
  const auto resumed = minimize(
      [&](const std::vector<double>& x) {
        ++resumed_calls;
        return bowl(x);
      },
      p, journal);
  const auto fresh = minimize(bowl, p);
  ASSERT_EQ(resumed.trace.size(), fresh.trace.size());
  for (size_t i = 0; i < fresh.trace.size(); ++i) EXPECT_EQ(resumed.trace[i].x, fresh.trace[i].x) << i;
  EXPECT_EQ(resumed_calls, static_cast<int>(fresh.trace.size()) - 7);  // the first 7 were replayed
  EXPECT_TRUE(resumed.trace[6].replayed);
  EXPECT_FALSE(resumed.trace[7].replayed);
  EXPECT_EQ(resumed.x, fresh.x);
  fs::remove(journal);
}

TEST(Optimize, AJournalOfAnotherObjectiveIsNotReplayed) {
  const fs::path journal =
      fs::temp_directory_path() / ("designer-journal-objective-" + std::to_string(::getpid()) + ".jsonl");
  fs::remove(journal);
  auto p = quadratic_problem(Algorithm::bobyqa);
  p.objective_name = "old objective";
  (void)minimize(bowl, p, journal);
  // Same problem, same points, another objective: every evaluation is run again.
  p.objective_name = "new objective";
  int calls = 0;
  const auto r = minimize(
      [&](const std::vector<double>& x) {
        ++calls;
        return bowl(x);
      },
      p, journal);
  EXPECT_EQ(calls, static_cast<int>(r.trace.size()));
  for (const auto& e : r.trace) EXPECT_FALSE(e.replayed);
  // Under its own name it replays.
  calls = 0;
  (void)minimize(
      [&](const std::vector<double>& x) {
        ++calls;
        return bowl(x);
      },
      p, journal);
  EXPECT_EQ(calls, 0);
  fs::remove(journal);
}

TEST(Optimize, AlgorithmNamesRoundTrip) {
  for (auto a : {Algorithm::bobyqa, Algorithm::cobyla, Algorithm::sbplx, Algorithm::neldermead, Algorithm::direct_l}) {
    EXPECT_EQ(parse_algorithm(algorithm_name(a)), a);
  }
  EXPECT_FALSE(parse_algorithm("newton"));
}

}  // namespace
}  // namespace designer::optimize
