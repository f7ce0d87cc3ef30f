// The analytic estimate (designer/estimate): Darnell–Mol against hand-checked numbers and its
// closed-form limit, the compression curve, the cone extension's trends, and the factor fit.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "designer/estimate/Estimate.hpp"
#include "designer/materials/Material.hpp"

namespace {

namespace fs = std::filesystem;
using namespace designer;
constexpr double kPi = std::numbers::pi;

materials::Material material(const char* name) {
  return materials::find_material(fs::path(DESIGNER_SOURCE_DIR) / "materials", name);
}

// The default channel: D 35 mm, root 25 mm (H 5 mm), lead 35 mm, land 3.5 mm.
constexpr double kBore = 35e-3, kDepth = 5e-3, kMean = kBore - kDepth, kLead = 35e-3;
const double kHelix = std::atan(kLead / (kPi * kMean));
const double kWidth = (kLead - 3.5e-3) * std::cos(kHelix);

TEST(Estimate, DarnellMolMatchesAHandCheckedChannel) {
  // By hand (Python, docs/physics.md §7): phi 20.3731°, K 0.651311, M 0.472205, theta 33.6149°,
  // eta 0.641590 for f_b = 1.0, f_s = 0.303.
  const double theta = estimate::conveying_angle(kBore, kMean, kHelix, 1.0, 0.303, kDepth, kWidth);
  EXPECT_NEAR(kHelix * 180 / kPi, 20.3731, 1e-4);
  EXPECT_NEAR(theta * 180 / kPi, 33.6149, 1e-3);
  EXPECT_NEAR(estimate::conveying_efficiency(theta, kHelix), 0.641590, 1e-5);
}

TEST(Estimate, NoScrewFrictionGivesTheClosedForm) {
  // f_s = 0: M = 0, tan(theta) = 1 / K = D / (D̄ tan(phi)), eta = D / (D + D̄ tan²(phi)),
  // whatever the barrel friction.
  for (double f_b : {0.2, 0.5, 1.0}) {
    const double theta = estimate::conveying_angle(kBore, kMean, kHelix, f_b, 0.0, kDepth, kWidth);
    const double closed = kBore / (kBore + kMean * std::pow(std::tan(kHelix), 2));
    EXPECT_NEAR(estimate::conveying_efficiency(theta, kHelix), closed, 1e-12) << f_b;
  }
}

TEST(Estimate, ThePlugTurnsWithTheScrewWhenTheBarrelIsNoGripperThanTheScrew) {
  // A smooth bore with the screw's own friction: no solution of cos = K sin + M, no conveying.
  EXPECT_EQ(estimate::conveying_angle(kBore, kMean, kHelix, 0.303, 0.303, kDepth, kWidth), 0.0);
  // More grip on the barrel conveys more.
  const double a = estimate::conveying_angle(kBore, kMean, kHelix, 0.6, 0.303, kDepth, kWidth);
  const double b = estimate::conveying_angle(kBore, kMean, kHelix, 1.2, 0.303, kDepth, kWidth);
  EXPECT_GT(a, 0);
  EXPECT_GT(b, a);
}

TEST(Estimate, BulkStrainFollowsTheCompressionTestThroughItsPoints) {
  const auto m = material("pe-hd-regrind");
  const double area = kPi / 4 * 0.045 * 0.045;
  const double height = 0.040 / (m.bulk_density_estimate * area);
  EXPECT_EQ(estimate::bulk_strain(m, 0), 0);
  EXPECT_NEAR(estimate::bulk_strain(m, m.p12.force / area), m.p12.travel / height, 1e-12);
  EXPECT_NEAR(estimate::bulk_strain(m, m.p3.force / area), m.p3.travel / height, 1e-12);
  EXPECT_NEAR(estimate::bulk_strain(m, 10 * m.p3.force / area), m.p3.travel / height, 1e-12);
  EXPECT_NEAR(estimate::bulk_strain(m, 0.5 * m.p12.force / area), 0.5 * m.p12.travel / height, 1e-12);
}

TEST(Estimate, WithoutAConeTheEstimateIsPlugFlowAtLooseBulkDensity) {
  params::FeedZoneSpec d;
  d.barrel.d_z_max = d.barrel.d;
  const auto m = material("pe-hd-virgin");
  const auto e = estimate::estimate(d, m);
  EXPECT_EQ(e.densification, 1.0);
  EXPECT_NEAR(e.eta, 0.641590, 1e-5);
  EXPECT_NEAR(e.m_rev_g, m.bulk_density_estimate * e.volume_per_rev_m3 * 1e3, 1e-9);
  estimate::Settings twice;
  twice.factor = 2;
  EXPECT_NEAR(estimate::estimate(d, m, twice).m_rev_g, 2 * e.m_rev_g, 1e-9);
}

TEST(Estimate, ASteeperConeCompressesRegrindMoreAndAWiderFillingZoneDemandsMore) {
  const auto regrind = material("pe-hd-regrind");
  const auto virgin = material("pe-hd-virgin");
  params::FeedZoneSpec d;
  double last = 0;
  for (double deg : {5.0, 10.0, 15.0}) {
    d.barrel.phi_z = deg * kPi / 180;
    const auto e = estimate::estimate(d, regrind);
    EXPECT_GT(e.available, last) << deg;
    EXPECT_GT(e.cone_pressure_pa, 0);
    last = e.available;
    // Regrind is the more compressible: the same cone buys it more.
    EXPECT_GT(e.available, estimate::estimate(d, virgin).available) << deg;
  }
  params::FeedZoneSpec narrow, wide;
  narrow.barrel.d_z_max = 38e-3;
  wide.barrel.d_z_max = 65e-3;
  EXPECT_GT(estimate::estimate(wide, regrind).demand, estimate::estimate(narrow, regrind).demand);
  // At 15° the cone could densify regrind more than a 38 mm filling zone asks for: the
  // filling zone limits; at 65 mm the cone does.
  narrow.barrel.phi_z = wide.barrel.phi_z = 15 * kPi / 180;
  EXPECT_EQ(estimate::estimate(narrow, regrind).limited_by, "filling zone");
  EXPECT_EQ(estimate::estimate(wide, regrind).limited_by, "cone pressure");
}

TEST(Estimate, FactorFitRecoversAScaleAndPredictsHeldOutPoints) {
  const std::vector<double> est{8, 9, 10, 11};
  std::vector<double> dem;
  for (double e : est) dem.push_back(1.7 * e);
  const auto exact = estimate::fit_factor(est, dem);
  EXPECT_NEAR(exact.factor, 1.7, 1e-12);
  EXPECT_EQ(exact.points, 4u);
  EXPECT_NEAR(exact.rms_relative_error, 0, 1e-12);
  EXPECT_NEAR(exact.held_out_rms_relative, 0, 1e-12);
  // Scatter: each point predicted without itself is worse than the fit that saw it.
  const std::vector<double> noisy{1.7 * 8 * 1.05, 1.7 * 9 * 0.96, 1.7 * 10 * 1.02, 1.7 * 11 * 0.97};
  const auto fit = estimate::fit_factor(est, noisy);
  EXPECT_NEAR(fit.factor, 1.7, 0.05);
  EXPECT_GT(fit.held_out_rms_relative, fit.rms_relative_error);
  // Missing DEM values are skipped; none at all keeps factor 1.
  EXPECT_EQ(estimate::fit_factor({8, 9}, {NAN, 15.3}).points, 1u);
  EXPECT_EQ(estimate::fit_factor({8}, {NAN}).factor, 1.0);
}

}  // namespace
