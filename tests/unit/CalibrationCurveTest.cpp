// The bulk-curve arithmetic of the calibration: the target through Table A1's points, the
// curve error and the knee of a bilinear curve, and reading a measured curve.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "designer/calibrate/Calibration.hpp"
#include "designer/core/Error.hpp"

namespace designer::calibrate {
namespace {

materials::Material pe_virgin() {
  materials::Material m;
  m.p12 = {11.04e-3, 6182};
  m.p3 = {20.20e-3, 47713};
  return m;
}

TEST(CalibrationCurve, TargetRunsThroughTheOriginP12AndTowardsP3UpTo20kN) {
  const auto c = target_curve(pe_virgin(), 20e3, 101);
  EXPECT_DOUBLE_EQ(c.travel.front(), 0);
  EXPECT_DOUBLE_EQ(c.force.front(), 0);
  EXPECT_NEAR(c.force.back(), 20e3, 1e-6);
  // 20 kN on the line through P12 and P3: 11.04 + 13818 / 4533.95 mm.
  EXPECT_NEAR(c.travel.back(), (11.04 + (20000 - 6182) / ((47713 - 6182) / (20.20 - 11.04))) * 1e-3, 1e-9);
  for (size_t i = 0; i < c.travel.size(); ++i) {
    if (c.travel[i] <= 11.04e-3) EXPECT_NEAR(c.force[i], 6182 / 11.04e-3 * c.travel[i], 1e-6);
  }
}

TEST(CalibrationCurve, ErrorIsZeroForTheTargetAndGrowsWithAnOffset) {
  const auto t = target_curve(pe_virgin());
  EXPECT_NEAR(curve_error(t, t), 0, 1e-12);
  auto scaled = t;
  for (auto& f : scaled.force) f *= 1.1;
  EXPECT_NEAR(curve_error(scaled, t), 0.1, 1e-9);
  // A curve that stops early is continued with its last slope.
  Curve short_curve;
  for (size_t i = 0; i < t.travel.size() / 2; ++i) {
    short_curve.travel.push_back(t.travel[i]);
    short_curve.force.push_back(t.force[i]);
  }
  EXPECT_GT(curve_error(short_curve, t), 0.05);  // the knee is missing
}

TEST(CalibrationCurve, KneeOfABilinearCurveIsFound) {
  const auto t = target_curve(pe_virgin(), 20e3, 201);
  const auto knee = fitted_knee(t);
  EXPECT_NEAR(knee.travel, 11.04e-3, 0.1e-3);
  EXPECT_NEAR(knee.force, 6182, 100);
}

TEST(CalibrationCurve, ABilinearCurveHasNoShapeFloor) {
  const auto m = pe_virgin();
  const auto t = target_curve(m, 20e3, 201);
  const double ratio = target_slope_ratio(m, std::nullopt);
  EXPECT_NEAR(ratio, 8.10, 0.01);  // docs/physics.md §4: K12 is this slope ratio
  for (const auto& b : {best_bilinear(t), best_bilinear(t, ratio)}) {
    EXPECT_LT(b.floor, 0.002);
    EXPECT_NEAR(b.knee.travel, 11.04e-3, 0.1e-3);
    EXPECT_NEAR(b.slope2 / b.slope1, ratio, 0.1);
  }
}

TEST(CalibrationCurve, ACurvedBulkCurveCannotMatchABilinearTargetBetterThanItsFloor) {
  // A smoothly stiffening curve like the simulated ones: F = a·x + b·x³ up to 20 kN.
  const auto m = pe_virgin();
  const auto t = target_curve(m);
  Curve curved;
  for (int i = 0; i <= 300; ++i) {
    const double x = 15e-3 * i / 300;
    curved.travel.push_back(x);
    curved.force.push_back(3e5 * x + 4.5e12 * x * x * x);
  }
  const auto free = best_bilinear(curved);
  const auto held = best_bilinear(curved, target_slope_ratio(m, std::nullopt));
  EXPECT_GT(free.floor, 0.02);
  EXPECT_GE(held.floor, free.floor - 1e-9);  // one parameter fewer
  // The target is one of the bilinear curves of the held ratio: its error is not below the floor.
  EXPECT_GE(curve_error(curved, t), held.floor - 1e-9);
  EXPECT_NEAR(curve_error(curved, curve_of(free)), free.floor, 1e-12);
}

TEST(CalibrationCurve, TheTangentKneeIsTheCornerOfABilinearCurveAndFollowsASmoothOne) {
  const auto m = pe_virgin();
  const auto knee = tangent_knee(target_curve(m, 20e3, 41));
  EXPECT_NEAR(knee.travel, 11.04e-3, 1e-9);
  EXPECT_NEAR(knee.force, 6182, 1e-6);
  // F = a·x + b·x³ up to 20 kN: the tangents meet later when the cubic stiffens later
  // (smaller b).
  const auto smooth = [](double b) {
    Curve c;
    for (int i = 0; i <= 400; ++i) {
      const double x = 20e-3 * i / 400;
      const double f = 3e5 * x + b * x * x * x;
      if (f > 20e3) break;
      c.travel.push_back(x);
      c.force.push_back(f);
    }
    return c;
  };
  const auto early = tangent_knee(smooth(6e9)), late = tangent_knee(smooth(3e9));
  EXPECT_GT(early.travel, 0);
  EXPECT_GT(late.travel, early.travel);
  // Its first slope: a, plus what the cubic adds below 10 % of the last force.
  EXPECT_GT(early.force / early.travel, 3e5);
  EXPECT_LT(early.force / early.travel, 4e5);
  // Too few points for a stage: no knee.
  EXPECT_DOUBLE_EQ(tangent_knee(Curve{{0, 1e-3}, {0, 100}}).travel, 0);
}

TEST(CalibrationCurve, AcceptanceComparesTheKneeAndTheEndForceWithTheTargets) {
  const auto m = pe_virgin();
  const auto t = target_curve(m, 20e3, 201);
  const auto goal = target_features(m, std::nullopt);
  EXPECT_DOUBLE_EQ(goal.knee_travel, 11.04e-3);
  EXPECT_NEAR(goal.end_force, 20e3, 1e-6);
  const auto same = feature_deviation(curve_features(t, t), goal);
  EXPECT_NEAR(same.knee, 0, 1e-9);
  EXPECT_NEAR(same.end_force, 0, 1e-9);
  EXPECT_TRUE(same.within({}));
  // The knee 10 % later at the same slopes: the knee misses by +10 % and the end force falls short.
  auto later = m;
  later.p12 = {1.1 * m.p12.travel, 1.1 * m.p12.force};
  later.p3 = {m.p3.travel + 0.1 * m.p12.travel, m.p3.force + 0.1 * m.p12.force};
  const auto d = feature_deviation(curve_features(target_curve(later, 20e3, 201), t), goal);
  EXPECT_NEAR(d.knee, 0.10, 1e-6);
  EXPECT_LT(d.end_force, -0.05);
  EXPECT_FALSE(d.within({}));
  // Every force 4 % high: the knee is where it was, the end force passes, a 3 % tolerance refuses it.
  auto stronger = t;
  for (auto& f : stronger.force) f *= 1.04;
  const auto s = feature_deviation(curve_features(stronger, t), goal);
  EXPECT_NEAR(s.knee, 0, 1e-9);
  EXPECT_NEAR(s.end_force, 0.04, 1e-9);
  EXPECT_TRUE(s.within({}));
  EXPECT_FALSE(s.within({.knee = 0.05, .end_force = 0.03}));
  EXPECT_NEAR(s.combined(), std::sqrt(0.5 * (s.knee * s.knee + 0.04 * 0.04)), 1e-12);
}

TEST(CalibrationCurve, BroydenFindsTheLawWhereBothMissesVanish) {
  // Misses that are linear in the unknowns and coupled like the bulk curve's: k11 raises the
  // end force and lowers the knee, δ12 lowers the end force and raises the knee.
  const std::vector<double> root = {5.2, -3.4};
  int calls = 0;
  const Misses linear = [&](const std::vector<double>& x) -> std::optional<FeatureDeviation> {
    ++calls;
    const double u = x[0] - root[0], v = x[1] - root[1];
    return FeatureDeviation{-1.1 * u + 0.3 * v, 2.0 * u - 2.6 * v};
  };
  const std::vector<double> x0 = {5.25, -3.38};
  const auto found = solve_misses(linear, x0, *linear(x0), 20, 0.001, 0.05);
  EXPECT_NEAR(found.x[0], root[0], 2e-3);
  EXPECT_NEAR(found.x[1], root[1], 2e-3);
  EXPECT_NE(found.stop_reason.find("within"), std::string::npos) << found.stop_reason;
  EXPECT_LE(found.evaluations, 5);      // x0, two slopes, one exact step (and one to confirm)
  EXPECT_EQ(found.evaluations, calls);  // x0 counts as one
  // A failing region: every point with x[0] > 5.27 fails; the search halves its steps and
  // still ends at the root's side.
  const Misses failing = [&](const std::vector<double>& x) -> std::optional<FeatureDeviation> {
    if (x[0] > 5.27) return std::nullopt;
    return linear(x);
  };
  const std::vector<double> far = {5.0, -3.6};
  const auto halved = solve_misses(failing, far, *failing(far), 30, 0.001, 0.05);
  EXPECT_NEAR(halved.x[0], root[0], 5e-3);
  EXPECT_NEAR(halved.x[1], root[1], 5e-3);
}

TEST(CalibrationCurve, MeasuredCurveFromCsvAndItsErrors) {
  const auto dir = std::filesystem::temp_directory_path();
  const auto good = dir / ("designer-curve-" + std::to_string(::getpid()) + ".csv");
  std::ofstream(good) << "travel_mm,force_n\n0,0\n5,2000\n10,5000\n15,20000\n";
  const auto c = read_curve_csv(good);
  ASSERT_EQ(c.travel.size(), 4u);
  EXPECT_DOUBLE_EQ(c.travel[2], 10e-3);
  EXPECT_DOUBLE_EQ(c.force[3], 20000);
  std::ofstream(good) << "travel_mm,force_n\n0,0\n5,2000\n4,5000\n";
  try {
    (void)read_curve_csv(good);
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(":4 = 4 mm: travel must increase"), std::string::npos) << e.what();
  }
  std::filesystem::remove(good);
}

TEST(CalibrationCurve, FidelitiesAreOrderedByCost) {
  const auto smoke = settings_for(params::Fidelity::smoke);
  const auto fast = settings_for(params::Fidelity::fast);
  const auto paper = settings_for(params::Fidelity::paper);
  EXPECT_LT(smoke.vessel_scale, fast.vessel_scale);
  EXPECT_GT(smoke.mass_scale, fast.mass_scale);
  EXPECT_DOUBLE_EQ(paper.mass_scale, 1);  // real masses
  EXPECT_DOUBLE_EQ(paper.vessel_scale, 1);
}

}  // namespace
}  // namespace designer::calibrate
