// designer optimize's search (study::optimize_design) on closed-form R(x) with noise of the
// DEM's size and injected failures: it converges, resumes identically after an interruption
// without repeating evaluations, scores failures and replicates the optimum. The real thing
// (DEM evaluations through the sweep's cache) is tests/optimize/optimize_test.sh.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <random>

#include "designer/core/Interrupt.hpp"
#include "designer/params/Study.hpp"
#include "designer/study/Optimize.hpp"
#include "designer/study/OptimizeReport.hpp"

namespace {

namespace fs = std::filesystem;
using namespace designer;

struct TempDir {
  fs::path path = fs::temp_directory_path() /
                  ("designer-optimize-test-" + std::to_string(::getpid()) + "-" + std::to_string(std::rand()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
};

// R(phi) = 1 + 0.03 (phi - 9.3) plus noise of sd 0.015 (the DEM's: CI ±0.03..0.05), the same
// for the same design and seed (as a cached DEM run); designs in [13, 13.6] fail.
class ClosedForm : public study::DesignEvaluator {
 public:
  double root = 9.3, noise = 0.015;
  int calls = 0, interrupt_after = -1;

  std::vector<study::DesignResult> evaluate(const std::vector<std::vector<double>>& designs, int seed) override {
    std::vector<study::DesignResult> out;
    for (const auto& x : designs) {
      if (interrupt_after >= 0 && calls >= interrupt_after) throw core::Interrupted{};
      ++calls;
      study::DesignResult d;
      d.label = std::to_string(x[0]);
      if (x[0] >= 13 && x[0] <= 13.6) {
        d.reason = "pe-hd-regrind: failed (injected)";
        out.push_back(d);
        continue;
      }
      std::mt19937 rng(static_cast<unsigned>(std::llround(x[0] * 1000)) * 7919u + static_cast<unsigned>(seed));
      std::normal_distribution<double> n(0, noise);
      d.ok = true;
      d.r = 1 + 0.03 * (x[0] - root) + n(rng);
      d.r_ci = 2 * noise;
      d.m_virgin = 10, d.m_virgin_ci = 0.2;
      d.m_regrind = 10 * d.r, d.m_regrind_ci = 0.2;
      out.push_back(d);
    }
    return out;
  }
};

study::OptimizeSettings settings() {
  study::OptimizeSettings s;
  s.names = {"barrel.phi_z_deg"};
  s.lower = {5};
  s.upper = {15};
  s.resolution = {0.01};
  s.max_evaluations = 20;
  s.r_tolerance = 0.02;
  s.replicates = 3;
  return s;
}

TEST(OptimizeDesign, FindsTheRootOfANoisyRWithinHalfADegree) {
  for (auto algorithm : {optimize::Algorithm::bobyqa, optimize::Algorithm::cobyla, optimize::Algorithm::sbplx}) {
    TempDir dir;
    ClosedForm model;
    auto s = settings();
    s.algorithm = algorithm;
    const auto r = study::optimize_design(s, model, dir.path, nullptr);
    ASSERT_EQ(r.x_best.size(), 1u);
    // |R - 1| <= 0.02 with slope 0.03/° and noise 0.015 allows about ±1.2°; the mean of
    // three seeds at the optimum must be within its own interval of 1.
    EXPECT_NEAR(r.x_best[0], 9.3, 1.3) << optimize::algorithm_name(algorithm);
    EXPECT_LE(r.trace.size(), 20u);
    EXPECT_EQ(r.replicates.size(), 3u);
    EXPECT_TRUE(std::isfinite(r.r_ci));
    EXPECT_LT(std::abs(r.r - 1), 0.02 + r.r_ci) << optimize::algorithm_name(algorithm);
  }
}

TEST(OptimizeDesign, ReplicatesAreTheMeanOfMoreSeedsWithATInterval) {
  TempDir dir;
  ClosedForm model;
  const auto r = study::optimize_design(settings(), model, dir.path, nullptr);
  ASSERT_EQ(r.replicates.size(), 3u);
  double sum = 0;
  for (const auto& d : r.replicates) sum += d.r;
  EXPECT_NEAR(r.r, sum / 3, 1e-12);
  // The seeds differ, so the replicates do (the noise is seeded by design and seed).
  EXPECT_NE(r.replicates[0].r, r.replicates[1].r);
  // Result and trace are on disk for the report.
  const auto loaded = study::load_optimize_result(dir.path);
  EXPECT_EQ(loaded.trace.size(), r.trace.size());
  EXPECT_EQ(loaded.x_best, r.x_best);
  EXPECT_NEAR(loaded.r, r.r, 1e-12);
  EXPECT_TRUE(fs::exists(r.folder / "trace.csv"));
}

TEST(OptimizeDesign, FailedDesignsScoreThePenaltyAndTheSearchGoesOn) {
  TempDir dir;
  ClosedForm model;
  model.root = 13.3;  // the root sits inside the failing band
  auto s = settings();
  s.max_evaluations = 15;
  const auto r = study::optimize_design(s, model, dir.path, nullptr);
  size_t failed = 0;
  for (const auto& t : r.trace) {
    if (!t.result.ok) {
      ++failed;
      EXPECT_EQ(t.objective, 1.0);
    }
  }
  EXPECT_GT(r.trace.size(), failed);  // it went on after failures
  EXPECT_TRUE(std::isfinite(r.r));    // and reports a design that has R
  EXPECT_FALSE(r.x_best[0] >= 13 && r.x_best[0] <= 13.6);
}

TEST(OptimizeDesign, AnInterruptedRunResumesOnTheSamePathWithoutRepeatingEvaluations) {
  TempDir whole, parts;
  ClosedForm reference;
  const auto uninterrupted = study::optimize_design(settings(), reference, whole.path, nullptr);

  ClosedForm first;
  first.interrupt_after = 4;
  EXPECT_THROW((void)study::optimize_design(settings(), first, parts.path, nullptr), core::Interrupted);
  EXPECT_EQ(first.calls, 4);
  ClosedForm second;
  const auto resumed = study::optimize_design(settings(), second, parts.path, nullptr);
  ASSERT_EQ(resumed.trace.size(), uninterrupted.trace.size());
  for (size_t i = 0; i < resumed.trace.size(); ++i) {
    EXPECT_EQ(resumed.trace[i].x, uninterrupted.trace[i].x) << i;
    EXPECT_EQ(resumed.trace[i].objective, uninterrupted.trace[i].objective) << i;
    EXPECT_EQ(resumed.trace[i].replayed, i < 4) << i;
  }
  EXPECT_EQ(resumed.x_best, uninterrupted.x_best);
  EXPECT_EQ(second.calls, reference.calls - 4);  // the four journalled ones were not repeated
}

TEST(OptimizeDesign, AResumedRunAnswersARevisitedDesignAsTheUninterruptedRunDid) {
  // A coarse resolution makes NLopt's points fall on designs it has had before, failing ones
  // included: a resumed run must take those from the journal, not evaluate them again.
  auto s = settings();
  s.resolution = {0.5};
  s.r_tolerance = 0.001;
  s.max_evaluations = 14;
  s.replicates = 1;
  TempDir whole, parts;
  ClosedForm reference;
  reference.root = 13.2;
  const auto uninterrupted = study::optimize_design(s, reference, whole.path, nullptr);
  ASSERT_LT(size_t(reference.calls), uninterrupted.trace.size());  // there were revisits
  ClosedForm first;
  first.root = 13.2;
  first.interrupt_after = 3;
  EXPECT_THROW((void)study::optimize_design(s, first, parts.path, nullptr), core::Interrupted);
  ClosedForm second;
  second.root = 13.2;
  const auto resumed = study::optimize_design(s, second, parts.path, nullptr);
  ASSERT_EQ(resumed.trace.size(), uninterrupted.trace.size());
  for (size_t i = 0; i < resumed.trace.size(); ++i) EXPECT_EQ(resumed.trace[i].x, uninterrupted.trace[i].x) << i;
  EXPECT_EQ(first.calls + second.calls, reference.calls);
}

TEST(OptimizeDesign, ThreeDesignsGiveTheLinesRootEvenWhenTheBestIsAtTheirEdge) {
  // BOBYQA's first three designs are 10, 12.5 and 7.5; with the root at 6.5 the best is 7.5,
  // 5° from 12.5: the line through all three (half the range) still crosses R = 1 at 6.5.
  TempDir dir;
  ClosedForm model;
  model.noise = 0;
  model.root = 6.5;
  auto s = settings();
  s.r_tolerance = 0.0001;
  s.max_evaluations = 3;
  s.replicates = 1;
  const auto r = study::optimize_design(s, model, dir.path, nullptr);
  ASSERT_EQ(r.trace.size(), 3u);
  EXPECT_DOUBLE_EQ(r.x_best[0], 7.5);
  ASSERT_TRUE(std::isfinite(r.r_one_at));
  EXPECT_NEAR(r.r_one_at, 6.5, 0.01);
}

TEST(OptimizeDesign, OneParameterGetsTheLocalLinesRootAndAnUncertainty) {
  TempDir dir;
  ClosedForm model;
  model.noise = 0;  // R = 1 + 0.03 (x - 9.3) exactly
  auto s = settings();
  s.r_tolerance = 0.0001;
  s.replicates = 2;
  const auto r = study::optimize_design(s, model, dir.path, nullptr);
  ASSERT_TRUE(std::isfinite(r.r_one_at));
  EXPECT_NEAR(r.r_one_at, 9.3, 0.01);
  // ± R's interval over the slope; with two identical replicates R's interval is 0.
  ASSERT_EQ(r.x_half_width.size(), 1u);
  EXPECT_NEAR(r.x_half_width[0], r.r_ci / 0.03, 1e-6);
}

TEST(OptimizeDesign, ScreeningStartsTheSearchAtTheAnalyticAnswer) {
  TempDir dir;
  ClosedForm model;
  auto s = settings();
  s.screen = true;
  s.analytic_r = [](const std::vector<double>& x) { return 1 + 0.03 * (x[0] - 9.0); };  // a biased estimate
  const auto r = study::optimize_design(s, model, dir.path, nullptr);
  EXPECT_GT(r.screening.size(), 5u);
  ASSERT_FALSE(r.trace.empty());
  EXPECT_NEAR(r.trace.front().x[0], 9.0, 0.1);  // the DEM search began where the estimate said
  EXPECT_NEAR(r.x_best[0], 9.3, 1.3);
}

// Two parameters: R = 1 on a line; the search must end on (near) it, inside the bounds.
class Plane : public study::DesignEvaluator {
 public:
  std::vector<study::DesignResult> evaluate(const std::vector<std::vector<double>>& designs, int /*seed*/) override {
    std::vector<study::DesignResult> out;
    for (const auto& x : designs) {
      study::DesignResult d;
      d.ok = true;
      d.r = truth(x);
      d.r_ci = 0.01;
      d.m_virgin = 10, d.m_regrind = 10 * d.r;
      out.push_back(d);
    }
    return out;
  }
  static double truth(const std::vector<double>& x) { return 1 + 0.03 * (x[0] - 12) + 0.01 * (x[1] - 50); }
};

study::OptimizeSettings two_parameters() {
  auto s = settings();
  s.names = {"barrel.phi_z_deg", "barrel.d_z_max_mm"};
  s.lower = {5, 38};
  s.upper = {15, 65};
  s.resolution = {0.01, 0.01};
  return s;
}

TEST(OptimizeDesign, TwoParametersEndOnTheRIsOneLine) {
  TempDir dir;
  Plane model;
  auto s = two_parameters();
  s.r_tolerance = 0.005;
  s.replicates = 1;
  const auto r = study::optimize_design(s, model, dir.path, nullptr);
  ASSERT_EQ(r.x_best.size(), 2u);
  EXPECT_LT(std::abs(Plane::truth(r.x_best) - 1), 0.01);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_GE(r.x_best[i], s.lower[i]);
    EXPECT_LE(r.x_best[i], s.upper[i]);
  }
  EXPECT_TRUE(std::isnan(r.r_one_at));  // a line of solutions, no single point
}

std::string contents(const fs::path& file) {
  std::ifstream in(file);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(OptimizeDesign, TheReportOfTwoParametersHasTheMapTheTraceAndTheOptimumsFiles) {
  TempDir dir;
  Plane model;
  auto s = two_parameters();
  s.max_evaluations = 8;
  s.replicates = 1;
  study::OptimumReportInput in;
  in.out = dir.path;
  in.result = study::optimize_design(s, model, dir.path, nullptr);
  in.analytic = study::sample_analytic(in.result, Plane::truth);
  in.command = "test";
  ASSERT_GE(in.result.trace.size(), 3u);
  in.process_window = {{60, in.result.trace[0].result, std::nullopt},
                       {100, in.result.trace[1].result, in.result.trace[2].result}};
  in.process_window[1].optimum->label = "optimum";
  in.process_window[1].standard->label = "standard";  // another design: drawn dashed
  const auto files = study::write_optimum_report(in, nullptr, false);
  const fs::path report = dir.path / "report" / "optimum";
  EXPECT_EQ(files.index, report / "index.html");
  for (const char* f :
       {"index.html", "figures/design_space.svg", "figures/trace_objective.svg", "figures/trace_phi_z_deg.svg",
        "figures/trace_d_z_max_mm.svg", "figures/half_section.svg", "figures/view_3d.svg", "figures/process_window.svg",
        "cad/cad/barrel.step", "cad/meshes/screw.glb", "optimum.toml"}) {
    EXPECT_TRUE(fs::exists(report / f) && fs::file_size(report / f) > 0) << f;
  }
  // The samples hold the estimate's R at the corners of the bounds.
  ASSERT_EQ(in.analytic.r.size(), 9u);
  EXPECT_NEAR(in.analytic.r[0][0], Plane::truth({s.lower[0], s.lower[1]}), 1e-12);
  EXPECT_NEAR(in.analytic.r[8][8], Plane::truth({s.upper[0], s.upper[1]}), 1e-12);
  // The optimum's study file holds the optimum's values.
  const auto optimum = params::load_study(report / "optimum.toml");
  EXPECT_NEAR(optimum.geometry.barrel.d_z_max * 1e3, in.result.x_best[1], 1e-9);

  // Kept beside the result and read back (what designer report does), the inputs rebuild the
  // same figures and tables.
  study::save_report_input(in);
  const std::string map = contents(report / "figures/design_space.svg");
  const std::string window = contents(report / "figures/process_window.svg");
  EXPECT_NE(window.find("regrind, standard (38 mm)"), std::string::npos);
  const std::string page = contents(report / "index.html");
  const auto step_written = fs::last_write_time(report / "cad/cad/barrel.step");
  fs::remove_all(report / "figures");
  fs::remove(report / "index.html");
  const auto again = study::load_report_input(dir.path);
  EXPECT_EQ(again.process_window.size(), 2u);
  EXPECT_FALSE(again.process_window[0].standard.has_value());
  (void)study::write_optimum_report(again, nullptr, false);
  // The same optimum: its CAD files are the published ones, linked, not exported again.
  EXPECT_EQ(fs::last_write_time(report / "cad/cad/barrel.step"), step_written);
  EXPECT_TRUE(fs::exists(report / "cad/meshes/screw.glb"));
  EXPECT_EQ(contents(report / "figures/design_space.svg"), map);
  EXPECT_EQ(contents(report / "figures/process_window.svg"), window);
  const auto table = [](const std::string& html) { return html.substr(html.find("<h2>Evaluations</h2>")); };
  EXPECT_EQ(table(contents(report / "index.html")), table(page));
}

TEST(OptimizeDesign, AReportWithoutKeptInputsNamesTheFileAndTheRemedy) {
  TempDir dir;
  ClosedForm model;
  auto s = settings();
  s.max_evaluations = 3;
  s.replicates = 1;
  (void)study::optimize_design(s, model, dir.path, nullptr);
  try {
    (void)study::load_report_input(dir.path);
    FAIL() << "expected an InputError";
  } catch (const core::InputError& error) {
    const std::string text = error.what();
    EXPECT_NE(text.find("report.json"), std::string::npos) << text;
    EXPECT_NE(text.find("run the same designer optimize command again"), std::string::npos) << text;
  }
}

TEST(OptimizeDesign, DesignsAreRoundedSoThatGridPointsHitTheCache) {
  auto s = settings();
  EXPECT_EQ(study::round_design(s, {7.5})[0], 7.5);
  EXPECT_EQ(study::round_design(s, {7.4999999})[0], 7.5);
  EXPECT_EQ(study::round_design(s, {7.123})[0], 7.12);
  EXPECT_EQ(study::round_design(s, {4.0})[0], 5.0);  // clamped to the bounds
}

TEST(OptimizeDesign, TheObjectiveIsRMinusOneSquaredWithAFloorPenalty) {
  study::DesignResult d;
  d.ok = true;
  d.r = 1.1;
  d.m_virgin = 8;
  EXPECT_NEAR(study::objective_of(d, 0), 0.01, 1e-12);
  EXPECT_NEAR(study::objective_of(d, 10), 0.01 + 0.04, 1e-12);
  d.ok = false;
  EXPECT_EQ(study::objective_of(d, 0), 1.0);
}

}  // namespace
