#include "designer/mesh/MeshChecks.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <unordered_map>

namespace designer::mesh {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalPoint = Kernel::Point_3;
using CgalMesh = CGAL::Surface_mesh<CgalPoint>;
namespace PMP = CGAL::Polygon_mesh_processing;

std::vector<CgalPoint> cgal_points(const TriangleMesh& mesh) {
  std::vector<CgalPoint> points;
  points.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) points.emplace_back(v[0], v[1], v[2]);
  return points;
}

std::vector<std::vector<std::size_t>> cgal_polygons(const TriangleMesh& mesh) {
  std::vector<std::vector<std::size_t>> polygons;
  polygons.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) polygons.push_back({t[0], t[1], t[2]});
  return polygons;
}

double distance(const Point& a, const Point& b) {
  return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

// Angle at vertex a of triangle (a, b, c), degrees.
double angle_deg(const Point& a, const Point& b, const Point& c) {
  const double ab = distance(a, b), ac = distance(a, c), bc = distance(b, c);
  if (ab == 0 || ac == 0) return 0;
  const double cosine = std::clamp((ab * ab + ac * ac - bc * bc) / (2 * ab * ac), -1.0, 1.0);
  return std::acos(cosine) * 180.0 / std::numbers::pi;
}

struct EdgeCounts {
  size_t boundary = 0;      // used by one triangle
  size_t non_manifold = 0;  // used by three or more
  size_t misoriented = 0;   // two triangles traverse it in the same direction
};

EdgeCounts count_edges(const TriangleMesh& mesh) {
  // Key: (min, max) vertex; value: uses in the (min->max) and (max->min) directions.
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::pair<int, int>> edges;
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const auto a = t[k], b = t[(k + 1) % 3];
      auto& uses = edges[{std::min(a, b), std::max(a, b)}];
      (a < b ? uses.first : uses.second)++;
    }
  }
  EdgeCounts counts;
  for (const auto& [edge, uses] : edges) {
    const int total = uses.first + uses.second;
    if (total == 1) ++counts.boundary;
    if (total > 2) ++counts.non_manifold;
    if (total == 2 && uses.first != 1) ++counts.misoriented;
  }
  return counts;
}

size_t count_duplicate_vertices(const TriangleMesh& mesh, double tolerance) {
  // Hash on a grid of the tolerance; compare within the cell and its neighbours.
  std::unordered_map<long long, std::vector<std::uint32_t>> grid;
  const auto cell = [&](double x) { return static_cast<long long>(std::floor(x / tolerance)); };
  const auto key = [](long long i, long long j, long long k) {
    return (i * 73856093LL) ^ (j * 19349663LL) ^ (k * 83492791LL);
  };
  size_t duplicates = 0;
  for (std::uint32_t v = 0; v < mesh.vertices.size(); ++v) {
    const auto& p = mesh.vertices[v];
    const long long i = cell(p[0]), j = cell(p[1]), k = cell(p[2]);
    bool found = false;
    for (long long di = -1; di <= 1 && !found; ++di)
      for (long long dj = -1; dj <= 1 && !found; ++dj)
        for (long long dk = -1; dk <= 1 && !found; ++dk) {
          const auto it = grid.find(key(i + di, j + dj, k + dk));
          if (it == grid.end()) continue;
          for (auto other : it->second) {
            if (distance(p, mesh.vertices[other]) <= tolerance) {
              found = true;
              break;
            }
          }
        }
    if (found) ++duplicates;
    grid[key(i, j, k)].push_back(v);
  }
  return duplicates;
}

}  // namespace

bool MeshReport::passed() const {
  return std::all_of(checks.begin(), checks.end(), [](const CheckResult& c) { return c.passed; });
}

std::string MeshReport::failures() const {
  std::string text;
  for (const auto& c : checks) {
    if (c.passed) continue;
    if (!text.empty()) text += "; ";
    text += fmt::format("{}: {} failed ({})", name, c.name, c.detail);
  }
  return text;
}

bool orient(TriangleMesh& mesh, MeshKind kind) {
  auto points = cgal_points(mesh);
  auto polygons = cgal_polygons(mesh);
  // orient_polygon_soup may duplicate points to split non-manifold vertices; we do not
  // accept that (it would hide a defect), so orient only meshes it leaves intact.
  const size_t vertex_count = points.size();
  if (!PMP::orient_polygon_soup(points, polygons) || points.size() != vertex_count) return false;
  if (kind == MeshKind::solid) {
    CgalMesh cgal;
    PMP::polygon_soup_to_polygon_mesh(points, polygons, cgal);
    if (!CGAL::is_closed(cgal)) return false;
    // Flip the whole soup if the closed mesh is inward-oriented.
    if (!PMP::is_outward_oriented(cgal)) {
      for (auto& polygon : polygons) std::reverse(polygon.begin(), polygon.end());
    }
  }
  for (size_t t = 0; t < polygons.size(); ++t) {
    for (int k = 0; k < 3; ++k) mesh.triangles[t][k] = static_cast<std::uint32_t>(polygons[t][k]);
  }
  return true;
}

FacingShares facing_shares(const TriangleMesh& mesh, const FacingAxis& axis) {
  const double length = std::sqrt(dot(axis.direction, axis.direction));
  const Point e{axis.direction[0] / length, axis.direction[1] / length, axis.direction[2] / length};
  double towards = 0, away = 0, total = 0;
  for (const auto& t : mesh.triangles) {
    const auto &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    const Point n = cross(sub(b, a), sub(c, a));
    const double twice_area = std::sqrt(dot(n, n));
    if (twice_area == 0) continue;
    total += twice_area;
    // From the centroid to the nearest point of the axis.
    const Point centroid{(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3, (a[2] + b[2] + c[2]) / 3};
    const Point w = sub(centroid, axis.origin);
    const double along = dot(w, e);
    const Point to_axis{e[0] * along - w[0], e[1] * along - w[1], e[2] * along - w[2]};
    const double distance_to_axis = std::sqrt(dot(to_axis, to_axis));
    if (distance_to_axis == 0) continue;
    const double cosine = dot(n, to_axis) / (twice_area * distance_to_axis);
    constexpr double kParallel = 0.0523;  // sin 3°
    if (cosine > kParallel) towards += twice_area;
    if (cosine < -kParallel) away += twice_area;
  }
  if (total == 0) return {};
  return {towards / total, away / total};
}

bool face_towards(TriangleMesh& mesh, const FacingAxis& axis) {
  const FacingShares shares = facing_shares(mesh, axis);
  if (shares.away <= shares.towards) return false;
  for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  return true;
}

MeshReport check(const TriangleMesh& mesh, const std::string& name, const MeshRequirements& requirements) {
  MeshReport report;
  report.name = name;
  report.kind = requirements.kind;
  report.triangles = mesh.triangles.size();
  report.vertices = mesh.vertices.size();
  const auto add = [&](std::string check_name, bool passed, std::string detail) {
    report.checks.push_back({std::move(check_name), passed, std::move(detail)});
  };
  if (mesh.empty()) {
    add("not_empty", false, "the mesh has no triangles");
    return report;
  }

  report.bbox_min = report.bbox_max = mesh.vertices.front();
  for (const auto& v : mesh.vertices) {
    for (int k = 0; k < 3; ++k) {
      report.bbox_min[k] = std::min(report.bbox_min[k], v[k]);
      report.bbox_max[k] = std::max(report.bbox_max[k], v[k]);
    }
  }
  const double diagonal = distance(report.bbox_min, report.bbox_max);

  report.min_edge = diagonal;
  report.min_angle_deg = 180;
  size_t slivers = 0, degenerate = 0;
  for (const auto& t : mesh.triangles) {
    const auto& a = mesh.vertices[t[0]];
    const auto& b = mesh.vertices[t[1]];
    const auto& c = mesh.vertices[t[2]];
    for (double edge : {distance(a, b), distance(b, c), distance(c, a)}) {
      report.min_edge = std::min(report.min_edge, edge);
      report.max_edge = std::max(report.max_edge, edge);
    }
    const double smallest = std::min({angle_deg(a, b, c), angle_deg(b, c, a), angle_deg(c, a, b)});
    report.min_angle_deg = std::min(report.min_angle_deg, smallest);
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || smallest < 1e-6) {
      ++degenerate;
    } else if (smallest < kMinAngleDeg) {
      ++slivers;
    }
  }
  report.area = area(mesh);

  const EdgeCounts edges = count_edges(mesh);
  add("degenerate_triangles", degenerate == 0, fmt::format("{} degenerate", degenerate));
  add("slivers", slivers == 0,
      fmt::format("{} triangles with an angle < {} deg; smallest {:.3f} deg", slivers, kMinAngleDeg,
                  report.min_angle_deg));
  const size_t duplicates = count_duplicate_vertices(mesh, 1e-9 * diagonal);
  add("duplicate_vertices", duplicates == 0, fmt::format("{} duplicates", duplicates));
  add("manifold", edges.non_manifold == 0,
      fmt::format("{} edges shared by more than two triangles", edges.non_manifold));
  add("consistent_orientation", edges.misoriented == 0,
      fmt::format("{} edges traversed twice in one direction", edges.misoriented));
  if (requirements.faces) {
    // A wall facing away from its particles would pull every touching particle through it.
    // Measured against the area that faces either way: the radial side walls of many deep
    // grooves face neither and can be most of a bore (64 grooves of 1.5 mm: 57 %).
    const FacingShares shares = facing_shares(mesh, *requirements.faces);
    add("faces_particles", shares.towards > 0 && shares.away < 0.01 * (shares.towards + shares.away),
        fmt::format("{:.1f} % of the area faces the particles' axis, {:.1f} % away from it (at most 1 % of the "
                    "area that faces either way)",
                    100 * shares.towards, 100 * shares.away));
  }
  if (requirements.max_edge > 0) {
    add("element_size", report.max_edge <= requirements.max_edge * (1 + 1e-9),
        fmt::format("longest edge {:.3f} mm, bound {:.3f} mm", report.max_edge * 1e3, requirements.max_edge * 1e3));
  }

  // CGAL needs a combinatorial manifold for the halfedge structure.
  const auto polygons = cgal_polygons(mesh);
  if (edges.non_manifold == 0 && PMP::is_polygon_soup_a_polygon_mesh(polygons)) {
    CgalMesh cgal;
    PMP::polygon_soup_to_polygon_mesh(cgal_points(mesh), polygons, cgal);
    const bool intersects = PMP::does_self_intersect<CGAL::Sequential_tag>(cgal);
    add("self_intersections", !intersects, intersects ? "triangles intersect" : "none");
    if (requirements.kind == MeshKind::solid) {
      const bool closed = CGAL::is_closed(cgal);
      add("closed", closed, fmt::format("{} boundary edges", edges.boundary));
      if (closed) {
        const bool outward = PMP::is_outward_oriented(cgal);
        add("outward_orientation", outward, outward ? "normals point out" : "normals point in");
      }
    }
  } else {
    add("polygon_mesh", false, "not a manifold polygon mesh (vertex or edge non-manifold)");
  }

  if (requirements.kind == MeshKind::solid) {
    report.volume = signed_volume(mesh);
    const auto compare = [&](std::string check_name, std::optional<double> reference) {
      if (!reference) return;
      const double deviation = (*report.volume - *reference) / *reference;
      const double limit = requirements.volume_tolerance;
      add(std::move(check_name), std::abs(deviation) <= limit,
          fmt::format("mesh {:.6g} mm3 vs {:.6g} mm3 ({:+.3f} %, limit {:.3g} %)", *report.volume * 1e9,
                      *reference * 1e9, 100 * deviation, 100 * limit));
    };
    compare("volume_vs_cad", requirements.cad_volume);
    compare("volume_vs_closed_form", requirements.closed_form_volume);
  }
  return report;
}

double volume_tolerance(int points_per_circle) {
  const double angle = 2 * std::numbers::pi / std::max(points_per_circle, 3);
  return std::max(kVolumeTolerance, 1.25 * angle * angle / 6);
}

}  // namespace designer::mesh
