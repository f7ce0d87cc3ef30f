#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "designer/params/Parameters.hpp"
#include "designer/params/Study.hpp"
#include "designer/params/Validate.hpp"

namespace {

using namespace designer;
namespace fs = std::filesystem;

fs::path write_temp(const std::string& name, const std::string& text) {
  const auto path = fs::temp_directory_path() / ("designer-test-" + name);
  std::ofstream(path) << text;
  return path;
}

std::string all_messages(const core::InputError& error) {
  return error.what();
}

TEST(Params, ShippedDefaultStudyEqualsBuiltInDefaults) {
  const auto study = params::load_study(fs::path(DESIGNER_SOURCE_DIR) / "sweeps/default.toml");
  const params::FeedZoneSpec defaults;
  for (const auto& info : params::geometry_parameters()) {
    EXPECT_DOUBLE_EQ(info.get(study.geometry), info.get(defaults)) << info.key;
  }
  EXPECT_TRUE(params::validate(study.geometry).empty());
}

TEST(Params, FeedZonesStudyHasThreePoints) {
  const auto study = params::load_study(fs::path(DESIGNER_SOURCE_DIR) / "sweeps/feed-zones.toml");
  const auto points = params::design_points(study);
  ASSERT_EQ(points.size(), 3u);
  EXPECT_DOUBLE_EQ(points[0].spec.barrel.d_z_max, 38e-3);
  EXPECT_DOUBLE_EQ(points[2].spec.barrel.d_z_max, 65e-3);
  EXPECT_EQ(points[1].label, "d_z_max_mm=50");
  EXPECT_TRUE(params::validate_study(study).empty());
}

TEST(Params, UnitsConvertAtTheBoundary) {
  params::FeedZoneSpec spec;
  params::find_parameter("barrel.phi_z_deg")->set(spec, 15);
  EXPECT_NEAR(spec.barrel.phi_z, 15 * std::numbers::pi / 180, 1e-15);
  params::find_parameter("barrel.d_z_max_mm")->set(spec, 65);
  EXPECT_DOUBLE_EQ(spec.barrel.d_z_max, 0.065);
  EXPECT_NEAR(params::cone_length(spec.barrel), 0.015 / std::tan(15 * std::numbers::pi / 180), 1e-15);
}

TEST(Params, ConeLengthOfThePhysicsDocExample) {
  params::BarrelSpec barrel;  // 50 mm / 10 deg: 42.5 mm (docs/physics.md §2)
  EXPECT_NEAR(params::cone_length(barrel) * 1e3, 42.53, 0.01);
}

TEST(Params, ReportsEveryProblemOfAFileWithLineNumbers) {
  const auto path = write_temp("bad.toml",
                               "[barrel]\n"
                               "d_mm = \"35\"\n"     // line 2: wrong type
                               "diameter_mm = 35\n"  // line 3: unknown key
                               "[barrel.grooves]\n"
                               "count = 8.5\n"  // line 5: not an integer
                               "[colour]\n");   // line 6: unknown section
  try {
    (void)params::load_study(path);
    FAIL() << "expected an InputError";
  } catch (const core::InputError& error) {
    ASSERT_EQ(error.issues().size(), 4u) << all_messages(error);
    const std::string text = all_messages(error);
    EXPECT_NE(text.find(":2: barrel.d_mm: wrong type: expected a number"), std::string::npos) << text;
    EXPECT_NE(text.find(":3: barrel.diameter_mm: unknown key (known in barrel: d_mm"), std::string::npos) << text;
    EXPECT_NE(text.find(":5: barrel.grooves.count: wrong type: expected an integer"), std::string::npos) << text;
    EXPECT_NE(text.find(":6: colour: unknown section"), std::string::npos) << text;
  }
}

TEST(Params, SyntaxErrorNamesTheLine) {
  const auto path = write_temp("syntax.toml", "[barrel]\nd_mm = = 3\n");
  try {
    (void)params::load_study(path);
    FAIL();
  } catch (const core::InputError& error) {
    EXPECT_NE(std::string(error.what()).find("syntax.toml:2"), std::string::npos) << error.what();
  }
}

TEST(Params, MissingFileIsInputError) {
  EXPECT_THROW((void)params::load_study("/nonexistent/study.toml"), core::InputError);
}

struct BadValue {
  const char* key;
  double value;
  const char* expected;  // part of the message
};

class ValidateRejects : public ::testing::TestWithParam<BadValue> {};

TEST_P(ValidateRejects, NamesKeyValueAndRange) {
  params::FeedZoneSpec spec;
  if (GetParam().value == 35) spec.barrel.grooves.count = 1;  // one groove may be as wide as the bore
  params::find_parameter(GetParam().key)->set(spec, GetParam().value);
  const auto issues = params::validate(spec);
  ASSERT_FALSE(issues.empty()) << GetParam().key;
  EXPECT_EQ(issues.front().where, GetParam().key);
  EXPECT_NE(issues.front().to_string().find(GetParam().expected), std::string::npos) << issues.front().to_string();
}

INSTANTIATE_TEST_SUITE_P(
    Rules, ValidateRejects,
    ::testing::Values(BadValue{"barrel.d_z_max_mm", 30, "= 30: must be >= barrel.d_mm (35 mm)"},
                      BadValue{"barrel.d_z_max_mm", 35.5,
                               "= 35.5: must be = barrel.d_mm (35 mm, no cone) or >= 36 mm: a cone with a step "
                               "under 0.5 mm meshes into slivers"},
                      BadValue{"hopper.opening_length_mm", 80,
                               "= 80: must be <= 79 mm: the opening lies centred over the filling zone"},
                      BadValue{"barrel.phi_z_deg", 0, "= 0: must be > 0 and < 90"},
                      BadValue{"barrel.phi_z_deg", 90, "= 90: must be > 0 and < 90"},
                      BadValue{"barrel.grooves.depth_mm", 15, "= 15: must be < barrel.wall_thickness_mm (15 mm)"},
                      BadValue{"barrel.grooves.width_mm", 14, "= 14: must be < 13.394 mm"},
                      BadValue{"screw.pitch_mm", 3.5, "= 3.5: must be > screw.flight_width_mm"},
                      BadValue{"screw.flight_depth_mm", 17.5, "= 17.5: must be < barrel.d_mm / 2 (17.5 mm)"},
                      BadValue{"hopper.height_mm", -5, "= -5: must be a finite length > 0 mm"},
                      BadValue{"barrel.filling_length_mm", 0, "= 0: must be a finite length > 0 mm"},
                      BadValue{"screw.clearance_mm", std::nan(""), "= nan: must be a finite length > 0 mm"},
                      BadValue{"barrel.length_mm", 100, "= 100: must be > 122.53"},
                      BadValue{"hopper.opening_width_mm", 50, "= 50: must be < barrel.d_z_max_mm (50 mm)"},
                      BadValue{"mesh.points_per_circle", 20, "= 20: must be between 36 and 360"},
                      BadValue{"screw.flights", 0, "= 0: must be between 1 and 6"},
                      BadValue{"screw.flights", 7, "= 7: must be between 1 and 6"},
                      BadValue{"screw.filling_extra_depth_mm", -1, "= -1: must be a finite length >= 0 mm"},
                      BadValue{"screw.filling_extra_depth_mm", 9,
                               "= 9: must be < 9 mm: the root under the filling zone keeps a diameter of at least "
                               "0.2 x barrel.d_mm"},
                      BadValue{"barrel.grooves.width_mm", 35, "= 35: must be < 35 mm"}));

TEST(Params, AConicalRootNeedsACone) {
  params::FeedZoneSpec spec;
  spec.screw.filling_extra_depth = 2e-3;
  EXPECT_TRUE(params::validate(spec).empty());
  spec.barrel.d_z_max = spec.barrel.d;
  const auto issues = params::validate(spec);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues.front().where, "screw.filling_extra_depth_mm");
  EXPECT_NE(issues.front().to_string().find("= 2: must be 0 when barrel.d_z_max_mm = barrel.d_mm"), std::string::npos)
      << issues.front().to_string();
}

TEST(Params, TheConicalRootIsDumpedOnlyWhenSet) {
  params::Study study;
  EXPECT_EQ(params::dump_study(study).find("filling_extra_depth_mm"), std::string::npos);
  study.geometry.screw.filling_extra_depth = 2e-3;
  const std::string text = params::dump_study(study);
  EXPECT_NE(text.find("filling_extra_depth_mm = 2\n"), std::string::npos) << text;
  const auto again = params::load_study(write_temp("conical-root.toml", text));
  EXPECT_NEAR(again.geometry.screw.filling_extra_depth, 2e-3, 1e-15);
}

TEST(Params, TheRootIsConicalUnderTheCone) {
  params::FeedZoneSpec spec;
  spec.screw.filling_extra_depth = 2e-3;  // root 21 mm under the filling zone, 25 mm after the cone
  EXPECT_NEAR(params::screw_root_diameter_at(spec, 0.0), 21e-3, 1e-15);
  EXPECT_NEAR(params::screw_root_diameter_at(spec, spec.barrel.filling_length), 21e-3, 1e-15);
  const double middle = 0.5 * (spec.barrel.filling_length + params::cone_end(spec.barrel));
  EXPECT_NEAR(params::screw_root_diameter_at(spec, middle), 23e-3, 1e-12);
  EXPECT_NEAR(params::screw_root_diameter_at(spec, params::cone_end(spec.barrel)), 25e-3, 1e-15);
  EXPECT_NEAR(params::screw_root_diameter_at(spec, spec.screw.length), 25e-3, 1e-15);
  EXPECT_FALSE(params::screw_is_swept(spec));
  EXPECT_EQ(params::screw_flight_end_gap(spec), 0.0);
  EXPECT_EQ(params::screw_root_kinks(spec),
            (std::vector<double>{spec.barrel.filling_length, params::cone_end(spec.barrel)}));
  spec.screw.length = 0.1;  // ends inside the cone: only the filling zone's end is on the screw
  EXPECT_EQ(params::screw_root_kinks(spec), (std::vector<double>{spec.barrel.filling_length}));
  spec.screw.filling_extra_depth = 0;  // a cylindrical root has none
  EXPECT_TRUE(params::screw_root_kinks(spec).empty());
}

TEST(Params, OneBadValueGivesOneMessage) {
  params::FeedZoneSpec spec;
  spec.barrel.d = std::nan("");
  const auto issues = params::validate(spec);
  ASSERT_EQ(issues.size(), 1u) << issues.size();
  EXPECT_EQ(issues.front().where, "barrel.d_mm");
}

TEST(Params, CanonicalDumpReadsBackIdentically) {
  params::Study study;
  study.name = "round-trip";
  study.geometry.barrel.phi_z = 7.5 * std::numbers::pi / 180;
  study.sweep.push_back({"barrel.d_z_max_mm", {38, 50}});
  const std::string text = params::dump_study(study);
  const auto path = write_temp("dump.toml", text);
  const auto again = params::load_study(path);
  EXPECT_EQ(params::dump_study(again), text);
  EXPECT_NEAR(again.geometry.barrel.phi_z, study.geometry.barrel.phi_z, 1e-15);
}

TEST(Params, ScrewSpeedsAreSortedCheckedAndOnlyDumpedWhenSet) {
  const auto path = write_temp("speeds.toml", "[study]\nspeeds_rpm = [150, 50, 100]\n");
  const auto study = params::load_study(path);
  EXPECT_EQ(study.speeds_rpm, (std::vector<double>{50, 100, 150}));
  const std::string text = params::dump_study(study);
  EXPECT_NE(text.find("speeds_rpm = [50, 100, 150]\n"), std::string::npos) << text;
  EXPECT_EQ(params::dump_study(params::load_study(write_temp("speeds-again.toml", text))), text);
  // A study without speeds dumps as before (the dump is part of evaluation identities).
  EXPECT_EQ(params::dump_study(params::Study{}).find("speeds_rpm"), std::string::npos);

  const auto bad = write_temp("bad-speeds.toml", "[study]\nspeeds_rpm = [5, 100, 100, \"fast\"]\n");
  try {
    (void)params::load_study(bad);
    FAIL() << "expected an InputError";
  } catch (const core::InputError& error) {
    const std::string text = error.what();
    ASSERT_EQ(error.issues().size(), 3u) << text;
    EXPECT_NE(text.find(":2: study.speeds_rpm = 5: must be in 10..300 1/min"), std::string::npos) << text;
    EXPECT_NE(text.find("study.speeds_rpm = 100: listed twice"), std::string::npos) << text;
    EXPECT_NE(text.find("study.speeds_rpm: wrong type"), std::string::npos) << text;
  }
}

TEST(Params, CommandLineOverrideWinsOverTheSweep) {
  params::Study study;
  study.sweep.push_back({"barrel.d_z_max_mm", {38, 50, 65}});
  std::vector<core::Issue> issues;
  params::set_parameter(study, "barrel.d_z_max_mm", "42", "--dz-max", issues);
  EXPECT_TRUE(issues.empty());
  EXPECT_TRUE(study.sweep.empty());
  EXPECT_DOUBLE_EQ(study.geometry.barrel.d_z_max, 0.042);
  params::set_parameter(study, "barrel.grooves.count", "many", "--grooves", issues);
  params::set_parameter(study, "no.such_key", "1", "--set no.such_key", issues);
  ASSERT_EQ(issues.size(), 2u);
  EXPECT_NE(issues[0].to_string().find("wrong type, expected an integer"), std::string::npos);
  EXPECT_NE(issues[1].to_string().find("unknown parameter 'no.such_key'"), std::string::npos);
}

}  // namespace

namespace {

TEST(Params, AShortNameResolvesWhenUniqueAndIsNamedAmbiguousOtherwise) {
  using namespace designer::params;
  ASSERT_NE(resolve_parameter("phi_z_deg"), nullptr);
  EXPECT_EQ(resolve_parameter("phi_z_deg")->key, "barrel.phi_z_deg");
  EXPECT_EQ(resolve_parameter("barrel.phi_z_deg")->key, "barrel.phi_z_deg");
  EXPECT_EQ(resolve_parameter("z_deg"), nullptr);      // only whole parts count
  EXPECT_EQ(resolve_parameter("length_mm"), nullptr);  // barrel's or screw's
  EXPECT_NE(unresolved_message("length_mm").find("barrel.length_mm"), std::string::npos);
  EXPECT_NE(unresolved_message("length_mm").find("screw.length_mm"), std::string::npos);
  EXPECT_NE(unresolved_message("nothing_mm").find("unknown parameter"), std::string::npos);
  // A short name in an override sets the full key and says so in the record.
  Study study;
  std::vector<designer::core::Issue> issues;
  set_parameter(study, "phi_z_deg", "12", "--set phi_z_deg", issues);
  EXPECT_TRUE(issues.empty());
  EXPECT_NEAR(study.geometry.barrel.phi_z * 180 / 3.141592653589793, 12, 1e-12);
  EXPECT_EQ(study.origin.count("barrel.phi_z_deg"), 1u);
}

}  // namespace
