#include "designer/mesh/TriangleMesh.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <queue>

namespace designer::mesh {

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

std::size_t split_long_edges(TriangleMesh& mesh, double max_edge) {
  using Edge = std::pair<std::uint32_t, std::uint32_t>;
  const auto length = [&](Edge e) {
    const auto d = sub(mesh.vertices[e.first], mesh.vertices[e.second]);
    return std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  };
  const auto key = [](std::uint32_t a, std::uint32_t b) { return Edge{std::min(a, b), std::max(a, b)}; };
  std::map<Edge, std::vector<std::size_t>> triangles_of;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) triangles_of[key(mesh.triangles[t][k], mesh.triangles[t][(k + 1) % 3])].push_back(t);
  }
  std::priority_queue<std::pair<double, Edge>> queue;
  for (const auto& [edge, users] : triangles_of) {
    if (length(edge) > max_edge) queue.push({length(edge), edge});
  }
  std::size_t splits = 0;
  while (!queue.empty()) {
    const Edge edge = queue.top().second;
    queue.pop();
    const auto found = triangles_of.find(edge);
    if (found == triangles_of.end()) continue;  // already split
    const std::vector<std::size_t> users = found->second;
    triangles_of.erase(found);
    const auto& a = mesh.vertices[edge.first];
    const auto& b = mesh.vertices[edge.second];
    const auto mid = static_cast<std::uint32_t>(mesh.vertices.size());
    mesh.vertices.push_back({(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2});
    ++splits;
    for (std::size_t t : users) {
      // (p, q, r) with edge (p, q) becomes (p, mid, r) and (mid, q, r): orientation kept.
      auto triangle = mesh.triangles[t];
      int k = 0;
      while (key(triangle[k], triangle[(k + 1) % 3]) != edge) ++k;
      const std::uint32_t p = triangle[k], q = triangle[(k + 1) % 3], r = triangle[(k + 2) % 3];
      const std::size_t second = mesh.triangles.size();
      mesh.triangles[t] = {p, mid, r};
      mesh.triangles.push_back({mid, q, r});
      if (!mesh.patches.empty()) mesh.patches.push_back(mesh.patches[t]);
      // Update the edge map: (q, r) now belongs to `second`; new edges (p, mid), (mid, q), (mid, r).
      auto& qr = triangles_of[key(q, r)];
      std::replace(qr.begin(), qr.end(), t, second);
      triangles_of[key(p, mid)].push_back(t);
      triangles_of[key(mid, q)].push_back(second);
      auto& mr = triangles_of[key(mid, r)];
      mr.push_back(t);
      mr.push_back(second);
      for (const Edge& e : {key(p, mid), key(mid, q), key(mid, r), key(p, r), key(q, r)}) {
        if (length(e) > max_edge) queue.push({length(e), e});
      }
    }
  }
  return splits;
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
    const Point n = cross(sub(mesh.vertices[t[1]], mesh.vertices[t[0]]), sub(mesh.vertices[t[2]], mesh.vertices[t[0]]));
    total += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  }
  return total;
}

}  // namespace designer::mesh
