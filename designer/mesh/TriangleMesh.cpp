#include "designer/mesh/TriangleMesh.hpp"

#include <algorithm>
#include <cmath>

namespace designer::mesh {
namespace {

Point sub(const Point& a, const Point& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Point cross(const Point& a, const Point& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

}  // namespace

TriangleMesh TriangleMesh::without_patches(const std::vector<int>& drop) const {
  TriangleMesh kept;
  std::vector<std::int64_t> remap(vertices.size(), -1);
  for (size_t t = 0; t < triangles.size(); ++t) {
    const int patch = patches.empty() ? 0 : patches[t];
    if (std::find(drop.begin(), drop.end(), patch) != drop.end()) continue;
    Triangle triangle{};
    for (int k = 0; k < 3; ++k) {
      auto& index = remap[triangles[t][k]];
      if (index < 0) {
        index = static_cast<std::int64_t>(kept.vertices.size());
        kept.vertices.push_back(vertices[triangles[t][k]]);
      }
      triangle[k] = static_cast<std::uint32_t>(index);
    }
    kept.triangles.push_back(triangle);
    if (!patches.empty()) kept.patches.push_back(patch);
  }
  return kept;
}

double signed_volume(const TriangleMesh& mesh) {
  double six_v = 0;
  for (const auto& t : mesh.triangles) {
    const auto& a = mesh.vertices[t[0]];
    const auto& b = mesh.vertices[t[1]];
    const auto& c = mesh.vertices[t[2]];
    const Point n = cross(b, c);
    six_v += a[0] * n[0] + a[1] * n[1] + a[2] * n[2];
  }
  return six_v / 6.0;
}

double area(const TriangleMesh& mesh) {
  double total = 0;
  for (const auto& t : mesh.triangles) {
    const Point n = cross(sub(mesh.vertices[t[1]], mesh.vertices[t[0]]),
                          sub(mesh.vertices[t[2]], mesh.vertices[t[0]]));
    total += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  }
  return total;
}

}  // namespace designer::mesh
