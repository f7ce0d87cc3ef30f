#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "designer/geometry/ClosedForm.hpp"

namespace {

using namespace designer;
using std::numbers::pi;

// Area of {x > 0, |y| < a, x² + y² < rho²} by brute-force midpoint integration.
double strip_area_numeric(double rho, double a) {
  const int n = 200000;
  double area = 0;
  for (int i = 0; i < n; ++i) {
    const double y = -a + (i + 0.5) * 2 * a / n;
    area += std::sqrt(rho * rho - y * y) * 2 * a / n;
  }
  return area;
}

TEST(ClosedForm, StripAreaMatchesIntegration) {
  EXPECT_NEAR(geometry::strip_area(20.5, 2), strip_area_numeric(20.5, 2), 1e-6);
  EXPECT_NEAR(geometry::strip_area(10, 10), pi * 100 / 2, 1e-9);  // the whole half disk
}

TEST(ClosedForm, BoreWithoutGroovesIsCylindersConeAndThroat) {
  params::FeedZoneSpec spec;
  spec.barrel.grooves.count = 0;
  const double rf = 0.025, r = 0.0175, lf = 0.08, lc = params::cone_length(spec.barrel);
  const double ln = spec.barrel.length - lf - lc;
  const double body = pi * rf * rf * lf + pi * lc * (rf * rf + rf * r + r * r) / 3 + pi * r * r * ln;
  const double throat = geometry::bore_volume(spec) - body;
  // The throat: 60 mm x 30 mm box from the filling bore up to y = R_outer (40 mm).
  EXPECT_GT(throat, 0.06 * 0.03 * (0.040 - 0.025));
  EXPECT_LT(throat, 0.06 * 0.03 * 0.040);
}

TEST(ClosedForm, GroovesAddTheirPrismsInTheNominalBore) {
  params::FeedZoneSpec spec;
  const double with = geometry::bore_volume(spec);
  spec.barrel.grooves.length_beyond_cone += 0.010;
  const double longer = geometry::bore_volume(spec);
  // 10 mm more of 8 grooves, each ~ width x depth (curved bottom: slightly more).
  const double prism = 8 * 0.004 * 0.003 * 0.010;
  EXPECT_NEAR(longer - with, prism, 0.02 * prism);
}

TEST(ClosedForm, BarrelIsTubeMinusBore) {
  params::FeedZoneSpec spec;
  spec.hopper.opening_width = 1e-9;  // no throat: exact tube minus bore
  const double ro = params::barrel_outer_diameter(spec.barrel) / 2;
  EXPECT_NEAR(geometry::barrel_part_volume(spec) + geometry::bore_volume(spec), pi * ro * ro * spec.barrel.length,
              1e-12);
}

TEST(ClosedForm, TheSweptScrewIsTheRootPlusTheFlightsSweep) {
  params::FeedZoneSpec spec;  // one flight from 1 mm to L - 1 mm - w
  const double r_root = 0.0125, r_tip = 0.0172;
  const double core = pi * r_root * r_root * spec.screw.length;
  const double turns = (spec.screw.length - 2e-3 - spec.screw.flight_width) / spec.screw.pitch;
  EXPECT_NEAR(geometry::screw_volume(spec) - core,
              pi * turns * spec.screw.flight_width * (r_tip * r_tip - r_root * r_root), 1e-15);
}

TEST(ClosedForm, LoftedFlightsFillTheirShareOfTheAnnulus) {
  params::FeedZoneSpec spec;
  const double r_root = 0.0125, r_tip = 0.0172, length = spec.screw.length;
  const double core = pi * r_root * r_root * length, annulus = pi * (r_tip * r_tip - r_root * r_root) * length;
  const double share = spec.screw.flight_width / spec.screw.pitch;
  for (int n : {2, 3, 6}) {
    spec.screw.flights = n;
    EXPECT_NEAR(geometry::screw_volume(spec), core + n * share * annulus, 1e-15) << n;
  }
}

TEST(ClosedForm, AConicalRootIsTwoCylindersAndAFrustum) {
  params::FeedZoneSpec spec;
  spec.screw.filling_extra_depth = 2e-3;  // root radius 10.5 mm under the filling zone, 12.5 mm after the cone
  const double a = 0.0105, b = 0.0125, r_tip = 0.0172, length = spec.screw.length;
  const double z_fill = spec.barrel.filling_length, z_cone = params::cone_end(spec.barrel);
  const double root =
      pi * (a * a * z_fill + (z_cone - z_fill) * (a * a + a * b + b * b) / 3 + b * b * (length - z_cone));
  const double share = spec.screw.flight_width / spec.screw.pitch;
  EXPECT_NEAR(geometry::screw_volume(spec), root + share * (pi * r_tip * r_tip * length - root), 1e-15);
}

}  // namespace
