// Our LIGGGHTS model against the reference law (designer/contact): the real engine, small
// and fast cases. The engine path comes from CMake; the inputs are in tests/engine/.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "designer/contact/TwoStageHysteresis.hpp"

namespace {

using designer::contact::TwoStageContact;
using designer::contact::TwoStageHysteresis;
namespace fs = std::filesystem;

// k11 1e4 N/m, r 8.09 (Table A1, PE-HD virgin), F12 0.05 N, e 0.87 (Table 2, PE-HD).
constexpr double kK11 = 1e4, kRatio = 8.09, kF12 = 0.05, kE = 0.87;
const TwoStageHysteresis kLaw = TwoStageHysteresis::from_restitution(kK11, kRatio, kF12, kE);

// Runs an input with -var pairs in a fresh folder; returns the thermo rows of `columns` numbers.
template <size_t columns = 3>
std::vector<std::array<double, columns>> run_engine(const std::string& input, const std::string& vars,
                                                    const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("designer-engine-" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string command = "cd '" + dir.string() +
                              "' && '" DESIGNER_LIGGGHTS "' -in '" DESIGNER_SOURCE_DIR "/tests/engine/" + input + "' " +
                              vars + " -log log.liggghts > screen.txt 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  std::ifstream log(dir / "log.liggghts");
  std::vector<std::array<double, columns>> rows;
  std::string line;
  while (std::getline(log, line)) {
    std::istringstream words(line);
    std::array<double, columns> row{};
    std::string extra;
    bool complete = true;
    for (auto& value : row) complete = complete && static_cast<bool>(words >> value);
    if (complete && !(words >> extra) && line.find_first_not_of(" 0123456789.e+-") == std::string::npos) {
      rows.push_back(row);
    }
  }
  return rows;
}

std::string law_vars() {
  std::ostringstream vars;
  vars << "-var k11 " << kK11 << " -var ratio " << kRatio << " -var f12 " << kF12 << " -var e " << kE;
  return vars.str();
}

// press.in in the derived (e) or the explicit-unloading form.
std::string press_vars(double k21 = 0, double k22 = 0) {
  std::ostringstream vars;
  vars << law_vars();
  if (k21 > 0) {
    vars << " -var unloading 'explicitUnloading on' -var k21 " << k21 << " -var k22 " << k22;
  } else {
    vars << " -var unloading '' -var k21 1 -var k22 1";
  }
  return vars.str();
}

// Replays press.in's overlaps through the reference law; returns the largest relative
// deviation where the force is above 1 % of F12 (below, the absolute deviation is checked).
double worst_deviation(const std::vector<std::array<double, 3>>& rows, const TwoStageHysteresis& law) {
  TwoStageContact reference(law);
  double largest = 0, worst = 0;
  size_t compared = 0;
  for (const auto& [step, z, force] : rows) {
    const double delta = 0.002 - z;  // sphere radius minus height above the wall
    const double expected = reference.update(delta);
    largest = std::max(largest, expected);
    if (expected > 0.01 * law.f12) {
      worst = std::max(worst, std::abs(force - expected) / expected);
      ++compared;
    } else {
      EXPECT_NEAR(force, expected, 0.01 * law.f12) << "step " << step;
    }
  }
  EXPECT_GT(compared, 3000u);
  EXPECT_GT(largest, 1.0);  // the reload went past the first maximum (~0.86 N)
  return worst;
}

TEST(EngineVsReference, ForceOverlapCurveMatchesOverLoadUnloadAndReload) {
  const auto rows = run_engine("press.in", press_vars(), "press");
  ASSERT_GT(rows.size(), 5000u);
  EXPECT_LT(worst_deviation(rows, kLaw), 0.01) << "largest relative deviation from the reference law";
}

TEST(EngineVsReference, ExplicitUnloadingStiffnessesAreUsed) {
  TwoStageHysteresis law = kLaw;
  law.k21 = 1.5 * law.k12;  // stiffer than e implies: less is given back
  law.k22 = 1.2 * law.k11;
  const auto rows = run_engine("press.in", press_vars(law.k21, law.k22), "press-explicit");
  ASSERT_GT(rows.size(), 5000u);
  EXPECT_LT(worst_deviation(rows, law), 0.01);
  EXPECT_GT(worst_deviation(rows, kLaw), 0.05) << "the explicit values must make a difference";
}

TEST(EngineVsReference, InconsistentExplicitUnloadingIsRejectedWithItsValues) {
  const fs::path dir = fs::temp_directory_path() / "designer-engine-press-bad";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string command = "cd '" + dir.string() +
                              "' && '" DESIGNER_LIGGGHTS "' -in '" DESIGNER_SOURCE_DIR "/tests/engine/press.in' " +
                              press_vars(0.5 * kLaw.k12, kLaw.k22) + " -log log.liggghts > screen.txt 2>&1";
  EXPECT_NE(std::system(command.c_str()), 0);
  std::ifstream screen(dir / "screen.txt");
  const std::string text((std::istreambuf_iterator<char>(screen)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("ERROR: model two_stage/hysteresis: types 1-1: need twoStageK21 (40450 N/m) >= k12"),
            std::string::npos)
      << text.substr(text.size() > 600 ? text.size() - 600 : 0);
}

// Rebound over impact speed for the wall (mode 1) and a sphere pair (mode 2).
void expect_restitution(int mode, const std::string& name) {
  for (double speed : {0.05, 0.5, 2.0}) {
    // About 200 steps per contact of the stiffest branch, and long enough to separate.
    std::ostringstream vars;
    vars << law_vars() << " -var mode " << mode << " -var v " << speed << " -var dt 2e-7 -var steps "
         << static_cast<int>(std::ceil((2e-4 / speed + 1e-3) / 2e-7));
    const auto rows = run_engine("impact.in", vars.str(), name + std::to_string(speed));
    ASSERT_FALSE(rows.empty());
    const auto& last = rows.back();
    const double out = mode == 1 ? last[1] : last[2] - last[1];  // separation speed
    EXPECT_NEAR(out / speed, kE, 0.01 * kE) << name << " at " << speed << " m/s";
  }
}

TEST(EngineVsReference, SphereWallImpactsRestituteE) {
  expect_restitution(1, "wall");
}
TEST(EngineVsReference, SphereSphereImpactsRestituteE) {
  expect_restitution(2, "pair");
}

// A particle whose centre is behind a plate mesh (tests/engine/<input>) and then let go: with
// one_sided it leaves in front of the plate, without it behind (as LIGGGHTS does), in either
// case farther than `clearance` from the plate (out of contact) and moving away.
void expect_one_sided_release(const std::string& input, double clearance, const std::string& name) {
  for (const std::string one_sided : {"yes", "no"}) {
    const auto rows =
        run_engine(input, "-var one_sided " + one_sided + " -var source " DESIGNER_SOURCE_DIR, name + "-" + one_sided);
    ASSERT_GT(rows.size(), 10u) << one_sided;
    const auto& last = rows.back();
    if (one_sided == "yes") {
      EXPECT_GT(last[1], clearance) << "in front of the plate and out of contact";
      EXPECT_GT(last[2], 0.0);
    } else {
      EXPECT_LT(last[1], -clearance) << "behind the plate and out of contact";
      EXPECT_LT(last[2], 0.0);
    }
  }
}

// Patch 0005: a sphere whose centre got behind a wall triangle is pushed back to the front
// with one_sided, and out through the back without (as LIGGGHTS does).
TEST(EngineVsReference, OneSidedWallPushesASpherePressedThroughItBack) {
  expect_one_sided_release("one_sided.in", 0.002, "one-sided");
}

// Patch 0006: the same for a regrind-like platelet lying flat with its centre 0.3 mm behind the
// plate (half its thickness is 0.6 mm): at fast's softened stiffness the bulk pressed platelets
// that deep into the barrel, and LIGGGHTS then pushed them on through it.
TEST(EngineVsReference, OneSidedWallPushesAPlateletPressedThroughItBack) {
  expect_one_sided_release("one_sided_superquadric.in", 0.0006, "one-sided-superquadric");
  for (const std::string one_sided : {"yes", "no"}) {
    // Wholly behind the plate (1 mm, half its thickness is 0.6 mm): not in this wall.
    const auto behind = run_engine("one_sided_superquadric.in",
                                   "-var z0 -0.001 -var one_sided " + one_sided + " -var source " DESIGNER_SOURCE_DIR,
                                   "one-sided-superquadric-behind-" + one_sided);
    ASSERT_GT(behind.size(), 10u) << one_sided;
    EXPECT_EQ(behind.back()[1], -0.001) << one_sided;
    EXPECT_EQ(behind.back()[2], 0.0) << one_sided;
  }
}

// Patch 0007: with one_sided_depth the wall is a solid that thick. A platelet wholly behind the
// plate with its centre 1 mm deep (flung through the barrel by the flight tip at fast, docs/
// conveying.md) is pushed back to the front when the depth reaches it, and left alone when the
// depth is shallower than its centre or one_sided is off.
TEST(EngineVsReference, OneSidedDepthPushesAPlateletWhollyBehindTheWallBack) {
  const auto run = [](const std::string& one_sided, const std::string& depth) {
    return run_engine(
        "one_sided_superquadric.in",
        "-var z0 -0.001 -var one_sided " + one_sided + " -var depth " + depth + " -var source " DESIGNER_SOURCE_DIR,
        "one-sided-depth-" + one_sided + "-" + depth);
  };
  const auto solid = run("yes", "0.0015");
  ASSERT_GT(solid.size(), 10u);
  EXPECT_GT(solid.back()[1], 0.0006) << "in front of the plate and out of contact";
  EXPECT_GT(solid.back()[2], 0.0);
  for (const auto& [one_sided, depth] : {std::pair{"yes", "0.0008"}, std::pair{"no", "0.0015"}}) {
    const auto rows = run(one_sided, depth);
    ASSERT_GT(rows.size(), 10u) << one_sided << " " << depth;
    EXPECT_EQ(rows.back()[1], -0.001) << one_sided << " " << depth;
    EXPECT_EQ(rows.back()[2], 0.0) << one_sided << " " << depth;
  }
}

// Patch 0008: a platelet whose centre is behind both faces of a concave crease and over neither
// (in the wedge behind the crease: a platelet flung through the bore between two facets, docs/
// conveying.md) is pushed back into the valley by one of them; before, neither took it.
TEST(EngineVsReference, OneSidedWallPushesAPlateletBehindAConcaveCreaseBack) {
  const auto rows =
      run_engine("one_sided_superquadric.in",
                 "-var mesh crease.stl -var x0 0.0 -var y0 0.002 -var one_sided yes -var source " DESIGNER_SOURCE_DIR,
                 "crease-yes");
  ASSERT_GT(rows.size(), 10u);
  EXPECT_GT(rows.back()[1], 0.0006) << "back in the valley and out of contact";
  EXPECT_GT(rows.back()[2], 0.0);
}

// Superquadric platelets (regrind-like, 6 x 4 x 1.2 mm, blockiness 6/2), tilted so that the
// normal force has a lever arm: columns step, vz1, vz2, fz1, translational and rotational energy.
TEST(EngineVsReference, SuperquadricPairConservesMomentumAndNeverGainsEnergy) {
  std::ostringstream vars;
  vars << law_vars() << " -var mode 2 -var v 1.0 -var dt 2e-7 -var steps 40000 -var source " DESIGNER_SOURCE_DIR;
  const auto rows = run_engine<6>("superquadric.in", vars.str(), "superquadric-pair");
  ASSERT_GT(rows.size(), 3000u);
  const double energy_before = rows.front()[4] + rows.front()[5];
  bool collided = false;
  for (const auto& row : rows) {
    ASSERT_TRUE(std::isfinite(row[3]) && std::isfinite(row[4]) && std::isfinite(row[5])) << "step " << row[0];
    EXPECT_NEAR(row[1] + row[2], 0.0, 1e-9) << "equal masses: momentum sum, step " << row[0];
    EXPECT_LE(row[4] + row[5], energy_before * (1 + 1e-9)) << "step " << row[0];
    collided = collided || row[1] < 0.5 - 1e-6;
  }
  EXPECT_TRUE(collided);
  EXPECT_GE(rows.back()[2] - rows.back()[1], 0.0) << "they must separate, not stick";
}

TEST(EngineVsReference, SuperquadricMeshImpactIsRepulsiveAndFinite) {
  std::ostringstream vars;
  vars << law_vars() << " -var mode 1 -var v 1.0 -var dt 2e-7 -var steps 20000 -var source " DESIGNER_SOURCE_DIR;
  const auto rows = run_engine<6>("superquadric.in", vars.str(), "superquadric-mesh");
  ASSERT_GT(rows.size(), 1000u);
  double largest_push = 0;
  for (const auto& row : rows) {
    ASSERT_TRUE(std::isfinite(row[3])) << "step " << row[0];
    EXPECT_GE(row[3], -1e-9) << "the plate may only push up, step " << row[0];
    largest_push = std::max(largest_push, row[3]);
  }
  EXPECT_GT(largest_push, 0.0) << "the platelet must have touched the plate";
  EXPECT_GT(rows.back()[1], 0.0) << "it rebounds";
  EXPECT_LT(rows.back()[1], 1.0) << "with less speed than it came in with";
}

}  // namespace
