// Mesh-property tests: real CAD (gmsh/OCC), real checks (CGAL), on named corner cases and
// seeded random valid designs. export_feed_zone() throws if any check fails; these tests
// also assert the properties directly, so that a check that silently stops checking is
// caught too.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <random>

#include "designer/geometry/ClosedForm.hpp"
#include "designer/geometry/FeedZoneExport.hpp"
#include "designer/mesh/MeshFiles.hpp"
#include "designer/params/Study.hpp"
#include "designer/params/Validate.hpp"

namespace {

using namespace designer;
namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180;

struct Case {
  std::string name;
  params::FeedZoneSpec spec;
  bool step = true;  ///< also write and check the STEP files (corner cases; random ones check meshes)
};

params::FeedZoneSpec shorter(params::FeedZoneSpec spec) {
  // Keep the tests fast: grooves that run 30 mm at most into the nominal bore (a groove's
  // run-out is the same at 30 mm as at 3 D) and just enough nominal bore after them. The
  // screw is what costs, and it costs by its length.
  auto& grooves = spec.barrel.grooves;
  grooves.length_beyond_cone = std::min(grooves.length_beyond_cone, 30e-3);
  spec.barrel.length = params::groove_end(spec.barrel) + 10e-3;
  spec.screw.length = std::min(spec.screw.length, spec.barrel.length);  // a shorter screw stays shorter
  return spec;
}

std::vector<Case> corner_cases() {
  std::vector<Case> cases;
  const auto add = [&](std::string name, auto edit) {
    params::FeedZoneSpec spec;
    edit(spec);
    cases.push_back({std::move(name), shorter(spec)});
  };
  // The corners (smallest and largest D_Z,max, phi_Z 5 and 15 deg, no and many
  // grooves) and ours (the standard feed zone, one groove, 2, 3 and 6 flights, conical
  // roots), paired so that each case costs one build: the screw's variants ride on barrels.
  add("default", [](auto&) {});
  add("standard_feed_zone_38_three_flights", [](auto& s) {
    s.barrel.d_z_max = 38e-3;
    s.screw.flights = 3;
  });
  add("phi_15_two_flights", [](auto& s) {
    s.barrel.phi_z = 15 * kDeg;
    s.screw.flights = 2;
  });
  add("no_grooves_conical_root", [](auto& s) {
    s.barrel.grooves.count = 0;
    s.screw.filling_extra_depth = 2e-3;
  });
  // As many grooves as validation allows, with lands of 0.2 mm: slabs that met at the axis
  // took OCC over 60 s to fuse here, and their side walls are most of the bore's area.
  add("many_grooves", [](auto& s) {
    s.barrel.grooves.count = 64;
    s.barrel.grooves.width = 1.5e-3;
  });
  add("one_groove_six_flights", [](auto& s) {
    s.barrel.grooves.count = 1;
    s.screw.flights = 6;
  });
  // A deep flight with a long lead, where a 24-point helix sweeps a solid whose OCC volume is
  // 0.4 % off and whose mesh then misses it by 0.8 % (random seed 6 found it; the sweep's
  // error is erratic, so the screw's numbers are its own): the helix is refined.
  add("deep_flight_long_lead", [](auto& s) {
    s.barrel.d = 43.94952152805803e-3;
    s.barrel.phi_z = 5.6425460749800065 * kDeg;
    s.barrel.filling_length = 51.10328211943873e-3;
    s.hopper.opening_length = 43e-3;
    s.screw.pitch = 46.50483620851933e-3;
    s.screw.flight_depth = 13.085292066693922e-3;
    s.screw.flight_width = 4.957256741585676e-3;
    s.screw.clearance = 0.3652803739973368e-3;
    s.screw.length = 101.36610967995755e-3;
  });
  // The smallest D_Z,max (= D, no cone) under a flight whose end face lies 0.19 degrees from
  // the root cylinder's seam, which left a strip of root that meshed into 0.7 degree slivers
  // (random seed 44 of 120 found it): the seam turns away.
  add("smallest_dz_max_no_cone_flight_end_at_the_roots_seam", [](auto& s) {
    s.barrel.d = 33.650834131216826e-3;
    s.barrel.d_z_max = s.barrel.d;
    s.screw.pitch = 29.853658846843647e-3;
    s.screw.flight_depth = 9.79350389535159e-3;
    s.screw.flight_width = 3.9618482780944464e-3;
    s.screw.clearance = 0.5527297109737844e-3;
    s.screw.length = 73.59236084997103e-3;
    s.mesh.max_size = 7.585642252594287e-3;
  });
  add("largest_dz_max_65_phi5_conical_root_two_flights", [](auto& s) {
    s.barrel.d_z_max = 65e-3;
    s.barrel.phi_z = 5 * kDeg;
    s.screw.flights = 2;
    s.screw.filling_extra_depth = 6e-3;
  });
  // A screw that ends inside the cone: the root's last kink is not on it.
  add("conical_root_screw_ends_in_the_cone", [](auto& s) {
    s.screw.filling_extra_depth = 3e-3;
    s.screw.length = s.barrel.filling_length + 0.5 * params::cone_length(s.barrel);
  });
  // Grooves that run out at the outlet: the barrel ends exactly where they do. They are as
  // wide as leaves lands of 0.4 mm, too little room for the slabs to start off the axis.
  params::FeedZoneSpec to_outlet = shorter(params::FeedZoneSpec{});
  to_outlet.barrel.grooves.width = 13e-3;
  to_outlet.barrel.length = params::groove_end(to_outlet.barrel);
  to_outlet.screw.length = to_outlet.barrel.length;
  cases.push_back({"wide_grooves_to_the_outlet", to_outlet});
  // Two flights whose loft at OCC's default degree bulges 0.14 mm past the tip radius at
  // z = 2 mm (random seed 138 of 280 found it): the screw is lofted again, cubic
  // (geometry/FeedZoneCad.cpp lofted_screw). Every value as the seed drew it.
  params::FeedZoneSpec bulge;
  bulge.barrel.d = 41.171533957819186e-3;
  bulge.barrel.d_z_max = 49.70906150670344e-3;
  bulge.barrel.phi_z = 10.832400401877305 * kDeg;
  bulge.barrel.filling_length = 66.21397874983194e-3;
  bulge.barrel.length = 126.98225453537309e-3;
  bulge.barrel.wall_thickness = 10.296288898308065e-3;
  bulge.barrel.grooves.count = 1;
  bulge.barrel.grooves.width = 1.230871822035835e-3;
  bulge.barrel.grooves.depth = 1.5853733695891443e-3;
  bulge.barrel.grooves.length_beyond_cone = 28.459179950629288e-3;
  bulge.hopper.opening_length = 49.05945135306796e-3;
  bulge.hopper.opening_width = 24.45709163115683e-3;
  bulge.hopper.height = 53.95777694109101e-3;
  bulge.hopper.top_length = 105.11996537199926e-3;
  bulge.hopper.top_width = 47.359134347569054e-3;
  bulge.screw.flights = 2;
  bulge.screw.pitch = 36.61432285970332e-3;
  bulge.screw.flight_depth = 5.543235282959883e-3;
  bulge.screw.flight_width = 4.880289514791443e-3;
  bulge.screw.clearance = 0.5538496008598216e-3;
  bulge.screw.length = 117.58553905205405e-3;
  bulge.mesh.max_size = 7.6387865264073405e-3;
  cases.push_back({"two_flights_whose_default_loft_bulges", bulge});
  return cases;
}

std::vector<Case> random_cases(int count) {
  std::vector<Case> cases;
  for (int seed = 1; seed <= count; ++seed) {
    std::mt19937 rng(static_cast<unsigned>(seed));
    const auto u = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
    const auto i = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
    params::FeedZoneSpec s;
    auto& b = s.barrel;
    b.d = u(25, 45) * 1e-3;
    b.d_z_max = b.d + u(0, 30) * 1e-3;
    if (b.d_z_max < b.d + 1e-3) b.d_z_max = b.d;  // a step under 0.5 mm is refused (params/Validate.cpp)
    b.phi_z = u(5, 15) * kDeg;
    b.filling_length = u(40, 70) * 1e-3;
    b.wall_thickness = u(10, 20) * 1e-3;
    b.grooves.count = i(0, 12);
    if (b.grooves.count > 0) {
      const double share = b.d * std::sin(std::numbers::pi / b.grooves.count);
      b.grooves.width = u(2e-3, std::min(5e-3, 0.8 * share));
      b.grooves.depth = u(1e-3, 4e-3);
      b.grooves.length_beyond_cone = u(10, 30) * 1e-3;
    }
    auto& h = s.hopper;
    h.opening_length = u(30e-3, b.filling_length);
    h.opening_length = std::min(h.opening_length, b.filling_length - 1e-3);  // params/Validate.cpp
    h.opening_width = u(15e-3, std::min(40e-3, 0.8 * b.d_z_max));
    h.height = u(50, 120) * 1e-3;
    h.top_length = h.opening_length + u(20, 60) * 1e-3;
    h.top_width = h.opening_width + u(20, 60) * 1e-3;
    auto& w = s.screw;
    w.pitch = b.d * u(0.8, 1.2);
    w.flight_depth = u(3e-3, 0.3 * b.d);
    w.flight_width = b.d * u(0.08, 0.12);
    w.clearance = u(0.2, 0.6) * 1e-3;
    s.mesh.max_size = u(5, 9) * 1e-3;
    s = shorter(s);
    w.length = s.barrel.length - u(0, 10) * 1e-3;
    // Half of the screws are the default kind (one flight, swept). The others are lofted
    // (geometry/FeedZoneCad.cpp), which costs twice as much: 2 or 3 flights, a conical root
    // under a cone, or both. The corners add six more lofted screws.
    if (u(0, 1) < 0.5) {
      const bool conical = b.d_z_max > b.d + 1e-3 && u(0, 1) < 0.5;
      s.screw.flights = conical && u(0, 1) < 0.5 ? 1 : i(2, 3);
      const double room = b.d / 2 - s.screw.flight_depth - 0.1 * b.d;  // params/Validate.cpp
      if (conical) s.screw.filling_extra_depth = u(0.2, 0.9) * std::min(room, 4e-3);
    }
    cases.push_back({"random_seed_" + std::to_string(seed), s, false});
  }
  return cases;
}

void PrintTo(const Case& c, std::ostream* os) {
  *os << c.name;
}

class FeedZoneMeshes : public ::testing::TestWithParam<Case> {};

TEST_P(FeedZoneMeshes, AreClosedCleanAndMatchTheCadAndTheClosedForm) {
  const auto& spec = GetParam().spec;
  // A failure prints the case as a study file: `designer export --study` reproduces it.
  params::Study study;
  study.name = GetParam().name;
  study.geometry = spec;
  SCOPED_TRACE("the case as a study file:\n" + params::dump_study(study));
  ASSERT_TRUE(params::validate(spec).empty()) << params::validate(spec).front().to_string();
  const fs::path dir = fs::temp_directory_path() / ("designer-geometry-" + GetParam().name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  geometry::ExportResult result;
  geometry::ExportOptions options;
  options.step = GetParam().step;
  ASSERT_NO_THROW(result = geometry::export_feed_zone(spec, options, dir));

  std::vector<std::string> names;
  for (const auto& m : result.meshes) {
    names.push_back(m.name);
    EXPECT_TRUE(m.passed()) << m.failures();
    EXPECT_LE(m.max_edge, spec.mesh.max_size * (1 + 1e-9)) << m.name;
    EXPECT_GE(m.min_angle_deg, mesh::kMinAngleDeg) << m.name;
    if (m.kind == mesh::MeshKind::solid) {
      ASSERT_TRUE(m.volume.has_value()) << m.name;
      EXPECT_GT(*m.volume, 0) << m.name << " must be oriented outward";
    }
    if (m.name == "bore_solid") {
      const double closed_form = geometry::bore_volume(spec);
      EXPECT_NEAR(*m.volume / closed_form, 1.0, mesh::kVolumeTolerance);
      EXPECT_NEAR(m.bbox_min[2], 0.0, 1e-9);
      EXPECT_NEAR(m.bbox_max[2], spec.barrel.length, 1e-9);
    }
    if (m.name == "screw") {
      EXPECT_NEAR(*m.volume / geometry::screw_volume(spec), 1.0, mesh::kVolumeTolerance);
    }
  }
  EXPECT_EQ(names, (std::vector<std::string>{"bore_solid", "barrel_bore", "hopper_solid", "hopper_walls", "outlet",
                                             "insertion", "screw"}));
  for (const auto& v : result.volumes) {
    if (v.closed_form) EXPECT_NEAR(v.occ / *v.closed_form, 1.0, v.tolerance) << v.part;
  }
  // The DEM surfaces and the screw are written as ASCII STL and read back whole.
  for (const auto& m : result.meshes) {
    const fs::path stl = dir / "meshes" / (m.name + ".stl");
    if (m.name == "bore_solid" || m.name == "hopper_solid") {
      EXPECT_FALSE(fs::exists(stl));
      continue;
    }
    ASSERT_TRUE(fs::exists(stl)) << stl;
    const auto read = mesh::read_mesh(stl);
    EXPECT_EQ(read.triangles.size(), m.triangles) << m.name;
    if (m.name == "screw") {
      // No vertex of the screw beyond its tip radius, at any angle: the barrel's clearance is
      // 0.2 mm at the least. The swept flight follows a spline helix through 24 points a turn,
      // which bulges by up to a micrometre (random seed 162 of 280: 0.8 um); a lofted screw's
      // tip is a spline surface through its sections (random seed 138 bulged 0.14 mm before
      // geometry/FeedZoneCad.cpp checked it).
      double r_max = 0;
      for (const auto& v : read.vertices) r_max = std::max(r_max, std::hypot(v[0], v[1]));
      EXPECT_LE(r_max, params::screw_tip_diameter(spec) / 2 + 5e-6);
    }
  }
  for (const char* part : {"barrel", "screw", "hopper"}) {
    EXPECT_EQ(fs::exists(dir / "cad" / (std::string(part) + ".step")), options.step) << part;
  }
  EXPECT_TRUE(fs::exists(dir / "mesh_report.json"));
  fs::remove_all(dir);
}

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  return info.param.name;
}

INSTANTIATE_TEST_SUITE_P(Corners, FeedZoneMeshes, ::testing::ValuesIn(corner_cases()), case_name);
// DESIGNER_RANDOM_CASES=120 runs more random cases, to hunt for designs that fail.
int random_case_count() {
  const char* count = std::getenv("DESIGNER_RANDOM_CASES");
  return count != nullptr && std::atoi(count) > 0 ? std::atoi(count) : 20;
}

INSTANTIATE_TEST_SUITE_P(Random, FeedZoneMeshes, ::testing::ValuesIn(random_cases(random_case_count())), case_name);

}  // namespace
