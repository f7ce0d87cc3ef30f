#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "designer/contact/TwoStageHysteresis.hpp"

namespace {

using designer::contact::TwoStageContact;
using designer::contact::TwoStageHysteresis;

// PE-HD-like law: k11 = 1e5 N/m, k12 = 8.09 k11 (Table A1's ratio), F12 = 0.5 N, e = 0.87.
const TwoStageHysteresis kLaw = TwoStageHysteresis::from_restitution(1e5, 8.09, 0.5, 0.87);

TEST(TwoStageHysteresis, DerivedStiffnessesFollowThePaper) {
  EXPECT_DOUBLE_EQ(kLaw.k12, 8.09e5);
  EXPECT_NEAR(kLaw.k21 / kLaw.k12, 1 / (0.87 * 0.87), 1e-12);
  EXPECT_NEAR(kLaw.k22 / kLaw.k11, 1 / (0.87 * 0.87), 1e-12);
  // Table A1, PE-HD virgin: K21/K12 = 10.68/8.09 and K22/K11 = 0.82/0.62 are 1/e² to 0.1 %/1 %.
  EXPECT_NEAR(10.68 / 8.09, kLaw.k21 / kLaw.k12, 2e-3);
  EXPECT_NEAR(0.82 / 0.62, kLaw.k22 / kLaw.k11, 2e-2);
  EXPECT_TRUE(kLaw.validate().empty());
}

TEST(TwoStageHysteresis, EnvelopeIsContinuousAtTheKnee) {
  const double knee = kLaw.knee_overlap();
  EXPECT_NEAR(kLaw.envelope(knee * (1 - 1e-9)), kLaw.f12, 1e-8);
  EXPECT_NEAR(kLaw.envelope(knee * (1 + 1e-9)), kLaw.f12, 1e-8);
  EXPECT_GT(kLaw.envelope(2 * knee), kLaw.envelope(knee));
}

TEST(TwoStageHysteresis, UnloadingIsContinuousAtDeltaMaxAndAtTheKneeForce) {
  const double delta_max = 3 * kLaw.knee_overlap();
  EXPECT_NEAR(kLaw.force(delta_max * (1 - 1e-12), delta_max), kLaw.envelope(delta_max), 1e-6);
  const double f_max = kLaw.envelope(delta_max);
  const double delta_a = delta_max - (f_max - kLaw.f12) / kLaw.k21;  // upper branch meets F12
  // One step h either side moves the force by at most the branch slope times h.
  const double h = 1e-12;
  EXPECT_NEAR(kLaw.force(delta_a + h, delta_max), kLaw.f12, 2 * kLaw.k21 * h);
  EXPECT_NEAR(kLaw.force(delta_a - h, delta_max), kLaw.f12, 2 * kLaw.k22 * h);
  // Never attractive; zero below the residual overlap.
  const double residual = kLaw.residual_overlap(delta_max);
  EXPECT_GT(residual, 0);
  EXPECT_NEAR(kLaw.force(residual, delta_max), 0, 1e-9);
  EXPECT_EQ(kLaw.force(0.5 * residual, delta_max), 0);
}

TEST(TwoStageHysteresis, ReloadingRetracesTheUnloadingLineThenFollowsTheEnvelope) {
  TwoStageContact contact(kLaw);
  const double delta_max = 2.5 * kLaw.knee_overlap();
  for (double d = 0; d <= delta_max; d += delta_max / 100) contact.update(d);
  const double back = 0.8 * delta_max;
  const double unloading = contact.update(back);
  const double reloaded = contact.update(0.9 * delta_max);
  EXPECT_NEAR(reloaded, kLaw.force(0.9 * delta_max, delta_max), 1e-12);
  EXPECT_LT(unloading, reloaded);
  EXPECT_NEAR(contact.update(1.2 * delta_max), kLaw.envelope(1.2 * delta_max), 1e-12);
  EXPECT_DOUBLE_EQ(contact.delta_max(), 1.2 * delta_max);
  contact.update(-1e-6);  // separation resets the history
  EXPECT_EQ(contact.delta_max(), 0);
  EXPECT_NEAR(contact.update(0.5 * kLaw.knee_overlap()), kLaw.envelope(0.5 * kLaw.knee_overlap()), 1e-12);
}

// Work integrated along the force path, independent of the closed forms.
double path_work(const TwoStageHysteresis& law, double delta_max, bool unloading) {
  const int n = 200000;
  double work = 0;
  for (int i = 0; i < n; ++i) {
    const double a = delta_max * i / n, b = delta_max * (i + 1) / n;
    const auto f = [&](double d) { return unloading ? law.force(d, delta_max) : law.envelope(d); };
    work += 0.5 * (f(a) + f(b)) * (b - a);
  }
  return work;
}

TEST(TwoStageHysteresis, EveryCycleReturnsESquaredOfTheWork) {
  for (double factor : {0.3, 1.0, 1.7, 4.0, 25.0}) {
    const double delta_max = factor * kLaw.knee_overlap();
    const double in = kLaw.loading_work(delta_max), out = kLaw.unloading_work(delta_max);
    EXPECT_NEAR(out / in, 0.87 * 0.87, 1e-12) << factor;
    EXPECT_NEAR(path_work(kLaw, delta_max, false) / in, 1.0, 1e-6) << factor;
    EXPECT_NEAR(path_work(kLaw, delta_max, true) / out, 1.0, 1e-4) << factor;
  }
}

TEST(TwoStageHysteresis, ImpactsRestituteE) {
  // A 4 mm PE-HD sphere (m = 0.032 g) on the law, integrated with velocity Verlet.
  const double mass = 0.945e3 * 4.0 / 3.0 * M_PI * std::pow(2e-3, 3);
  for (double speed : {0.1, 1.0, 5.0}) {
    TwoStageContact contact(kLaw);
    const double dt = 2e-3 * M_PI * std::sqrt(mass / kLaw.k21);  // ~1/500 of the stiffest contact time
    double x = 0, v = speed, a = 0;
    do {
      x += v * dt + 0.5 * a * dt * dt;
      const double a_new = -contact.update(x) / mass;
      v += 0.5 * (a + a_new) * dt;
      a = a_new;
    } while (x > 0 || v > 0);
    EXPECT_NEAR(-v / speed, 0.87, 0.01 * 0.87) << speed;
  }
}

TEST(TwoStageHysteresis, InfiniteKneeIsWaltonBraun) {
  const auto law = TwoStageHysteresis::from_restitution(1e5, 8.09, std::numeric_limits<double>::infinity(), 0.8);
  EXPECT_TRUE(law.validate().empty());
  const double delta_max = 1e-4;
  EXPECT_DOUBLE_EQ(law.envelope(delta_max), 1e5 * delta_max);
  EXPECT_NEAR(law.force(0.9 * delta_max, delta_max), 1e5 * delta_max - (1e5 / 0.64) * 0.1 * delta_max, 1e-12);
}

TEST(TwoStageHysteresis, InconsistentParametersAreNamed) {
  TwoStageHysteresis law = kLaw;
  law.k21 = 0.5 * law.k12;
  auto issues = law.validate();
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_NE(issues[0].to_string().find("k21 = "), std::string::npos);
  EXPECT_NE(issues[0].to_string().find("must be >= k12"), std::string::npos);
  law = kLaw;
  law.k11 = -1;
  law.f12 = std::nan("");
  EXPECT_EQ(law.validate().size(), 2u);
}

}  // namespace
