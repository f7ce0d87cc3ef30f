#pragma once
// The project's triangle surface mesh: shared vertices, triangles, and the CAD face each
// triangle came from. No third-party types (CGAL and assimp stay inside mesh/*.cpp).

#include <array>
#include <cstdint>
#include <vector>

namespace designer::mesh {

using Point = std::array<double, 3>;  ///< m
using Triangle = std::array<std::uint32_t, 3>;

/// Point algebra for the mesh's own measurements.
[[nodiscard]] inline Point sub(const Point& a, const Point& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
[[nodiscard]] inline Point cross(const Point& a, const Point& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
[[nodiscard]] inline double dot(const Point& a, const Point& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

struct TriangleMesh {
  std::vector<Point> vertices;      ///< m
  std::vector<Triangle> triangles;  ///< indices into vertices
  std::vector<int> patches;         ///< per triangle: CAD face id; empty when unknown

  [[nodiscard]] bool empty() const noexcept { return triangles.empty(); }

  /// The triangles whose patch is not in `drop`, with unused vertices removed.
  [[nodiscard]] TriangleMesh without_patches(const std::vector<int>& drop) const;
};

/// Splits every edge longer than `max_edge` at its midpoint (longest edge first, both
/// triangles of the edge together, so the mesh stays conforming) until none is longer.
/// Mesh generators overshoot their target size now and then; this makes the size bound
/// hold exactly. Returns the number of splits.
std::size_t split_long_edges(TriangleMesh& mesh, double max_edge);

/// Signed enclosed volume (divergence theorem), m³; positive for an outward-oriented
/// closed mesh.
[[nodiscard]] double signed_volume(const TriangleMesh& mesh);

/// Total area, m².
[[nodiscard]] double area(const TriangleMesh& mesh);

}  // namespace designer::mesh
