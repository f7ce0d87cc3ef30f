#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "designer/mesh/MeshChecks.hpp"
#include "designer/mesh/MeshFiles.hpp"
#include "designer/mesh/TriangleMesh.hpp"

namespace {

using namespace designer::mesh;
namespace fs = std::filesystem;

// Unit cube (1 m), 12 triangles, outward.
TriangleMesh cube() {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  m.triangles = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                 {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  m.patches = {1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6};
  return m;
}

const CheckResult* find(const MeshReport& r, const std::string& name) {
  for (const auto& c : r.checks) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

TEST(Mesh, CubePassesAllSolidChecks) {
  const auto report = check(cube(), "cube", {MeshKind::solid, 1.5, 1.0, 1.0});
  EXPECT_TRUE(report.passed()) << report.failures();
  EXPECT_NEAR(*report.volume, 1.0, 1e-12);
  EXPECT_NEAR(report.area, 6.0, 1e-12);
}

TEST(Mesh, OrientRepairsFlippedTrianglesAndTurnsOutward) {
  auto m = cube();
  std::swap(m.triangles[3][1], m.triangles[3][2]);  // one flipped
  EXPECT_FALSE(check(m, "cube", {MeshKind::solid}).passed());
  ASSERT_TRUE(orient(m, MeshKind::solid));
  EXPECT_TRUE(check(m, "cube", {MeshKind::solid}).passed());
  for (auto& t : m.triangles) std::swap(t[1], t[2]);  // all inward
  ASSERT_TRUE(orient(m, MeshKind::solid));
  EXPECT_GT(signed_volume(m), 0);
}

TEST(Mesh, FaceTowardsTurnsAWallToItsAxisAndTheCheckSeesIt) {
  // The outward cube around the vertical line through its centre: the four sides face away
  // from it, top and bottom are parallel to it.
  auto m = cube();
  const FacingAxis axis{{0.5, 0.5, 0}, {0, 0, 2}};
  const auto before = facing_shares(m, axis);
  EXPECT_NEAR(before.away, 4.0 / 6, 1e-12);
  EXPECT_NEAR(before.towards, 0.0, 1e-12);
  MeshRequirements wall{MeshKind::surface, 0, {}, {}};
  wall.faces = axis;
  const auto* failed = find(check(m, "cube", wall), "faces_particles");
  ASSERT_NE(failed, nullptr);
  EXPECT_FALSE(failed->passed) << failed->detail;
  EXPECT_TRUE(face_towards(m, axis));
  EXPECT_NEAR(facing_shares(m, axis).towards, 4.0 / 6, 1e-12);
  EXPECT_FALSE(face_towards(m, axis)) << "already facing: unchanged";
  const auto report = check(m, "cube", wall);
  EXPECT_TRUE(find(report, "faces_particles")->passed) << find(report, "faces_particles")->detail;
  EXPECT_LT(signed_volume(m), 0) << "every triangle flipped";
}

TEST(Mesh, SideWallsThatFaceNeitherWayDoNotFailAWallThatFacesItsAxis) {
  // Around the z axis: a groove's floor facing the axis (area 1) and its radial side wall,
  // parallel to the axis (area 4), as in a bore of many deep grooves.
  TriangleMesh m;
  m.vertices = {{1, -1, 0}, {1, 1, 0}, {1, 0, 1}, {1, 0, 0}, {3, 0, 0}, {1, 0, 4}};
  m.triangles = {{0, 2, 1}, {3, 4, 5}};
  const FacingAxis axis{{0, 0, 0}, {0, 0, 1}};
  MeshRequirements wall{MeshKind::surface, 0, {}, {}};
  wall.faces = axis;
  ASSERT_NEAR(facing_shares(m, axis).towards, 0.2, 1e-12);
  const auto* facing = find(check(m, "groove", wall), "faces_particles");
  ASSERT_NE(facing, nullptr);
  EXPECT_TRUE(facing->passed) << facing->detail;
  // A small floor facing away, 5 % of the area that faces either way: a wall to fail.
  m.vertices.insert(m.vertices.end(), {{-1, -0.1, 0}, {-1, 0.1, 0}, {-1, 0, 0.5}});
  m.triangles.push_back({6, 8, 7});
  ASSERT_NEAR(facing_shares(m, axis).away, 0.05 / 5.05, 1e-12);
  facing = find(check(m, "groove", wall), "faces_particles");
  EXPECT_FALSE(facing->passed) << facing->detail;
}

TEST(Mesh, OpenSolidFailsClosed) {
  const auto open = cube().without_patches({2});
  const auto report = check(open, "lidless", {MeshKind::solid, 0, 1.0, std::nullopt});
  EXPECT_FALSE(report.passed());
  ASSERT_NE(find(report, "closed"), nullptr);
  EXPECT_FALSE(find(report, "closed")->passed);
  EXPECT_NE(report.failures().find("lidless: closed failed"), std::string::npos);
  // As a DEM surface the same mesh is fine: boundaries are allowed.
  EXPECT_TRUE(check(open, "lidless", {MeshKind::surface}).passed());
}

TEST(Mesh, VolumeOutsideToleranceFails) {
  const auto report = check(cube(), "cube", {MeshKind::solid, 0, 1.01, std::nullopt});
  EXPECT_FALSE(find(report, "volume_vs_cad")->passed);
}

TEST(Mesh, DetectsDuplicatesSliversAndSize) {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0.5, 0.001, 0}, {0, 0, 0}};
  m.triangles = {{0, 1, 2}};
  auto report = check(m, "strip", {MeshKind::surface, 0.5});
  EXPECT_FALSE(find(report, "slivers")->passed);
  EXPECT_FALSE(find(report, "element_size")->passed);
  EXPECT_FALSE(find(report, "duplicate_vertices")->passed);
}

TEST(Mesh, DetectsSelfIntersection) {
  TriangleMesh m;  // two triangles piercing each other
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.2, 0.2, -0.5}, {0.3, 0.2, 0.5}, {0.2, 0.3, 0.5}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  EXPECT_FALSE(find(check(m, "pierced", {MeshKind::surface}), "self_intersections")->passed);
}

TEST(Mesh, SplitLongEdgesKeepsTheMeshClosedAndTheVolume) {
  auto m = cube();
  const size_t splits = split_long_edges(m, 0.3);
  EXPECT_GT(splits, 0u);
  const auto report = check(m, "fine cube", {MeshKind::solid, 0.3, 1.0, std::nullopt});
  EXPECT_TRUE(report.passed()) << report.failures();
  EXPECT_LE(report.max_edge, 0.3);
  EXPECT_EQ(m.patches.size(), m.triangles.size());
}

TEST(Mesh, FilesRoundTripThroughAssimp) {
  const auto dir = fs::temp_directory_path() / "designer-mesh-files";
  fs::create_directories(dir);
  const auto m = cube();
  for (auto format :
       {MeshFormat::stl, MeshFormat::obj, MeshFormat::ply, MeshFormat::gltf, MeshFormat::glb, MeshFormat::threemf}) {
    const auto path = dir / ("cube" + std::string(extension(format)));
    write_mesh(m, format, "cube", path);
    const auto back = read_mesh(path);
    EXPECT_EQ(back.triangles.size(), 12u) << format_name(format);
    EXPECT_NEAR(std::abs(signed_volume(back)), 1.0, 1e-6) << format_name(format);
  }
  std::ifstream stl(dir / "cube.stl");
  std::string first;
  stl >> first;
  EXPECT_EQ(first, "solid");  // ASCII: LIGGGHTS reads no binary STL
  EXPECT_FALSE(parse_mesh_format("dwg").has_value());
  fs::remove_all(dir);
}

}  // namespace
