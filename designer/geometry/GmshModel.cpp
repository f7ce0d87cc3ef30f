#include "designer/geometry/GmshModel.hpp"

#include <fmt/format.h>
#include <gmsh.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "designer/core/Text.hpp"

namespace designer::geometry::detail {

namespace {
constexpr double kSizeOvershoot = 1.15;
}  // namespace

GmshSession::GmshSession() {
  gmsh::initialize();
  gmsh::option::setNumber("General.Terminal", 0);
  gmsh::option::setNumber("General.Verbosity", 1);
  // One thread: parallelism comes from running parts in separate processes.
  gmsh::option::setNumber("General.NumThreads", 1);
}

GmshSession::~GmshSession() {
  gmsh::finalize();
}

void new_model(const std::string& name) {
  gmsh::model::add(name);
  gmsh::model::setCurrent(name);
}

std::vector<int> boundary_surfaces(int volume) {
  gmsh::vectorpair boundary;
  gmsh::model::getBoundary({{3, volume}}, boundary, false, false, false);
  std::vector<int> tags;
  for (const auto& [dim, tag] : boundary) tags.push_back(std::abs(tag));
  return tags;
}

std::array<double, 6> bounding_box(int dim, int tag) {
  std::array<double, 6> box{};
  gmsh::model::getBoundingBox(dim, tag, box[0], box[1], box[2], box[3], box[4], box[5]);
  return box;
}

double occ_volume(int volume) {
  double mass = 0;
  gmsh::model::occ::getMass(3, volume, mass);
  return mass;
}

// A straight line on a curved face is sized at this multiple of the curved face's size.
constexpr double kLineOnCurvedFaceFactor = 2.0;

void mesh_surfaces(double max_size_mm, int points_per_circle) {
  // Size rule: planes, and straight lines between planes, take the maximum size; every curved
  // entity takes 2π ρ / N, with ρ the distance from the screw axis, which resolves each circle
  // around the axis (bore, cone, root, flight tip) with N edges. This is much cheaper than
  // gmsh's curvature estimate and gives the same sizes on our surfaces of revolution. A
  // straight line on a curved face (a groove's edge along the bore) takes twice that: at the
  // maximum size the triangles beside it spanned the curve (grooves 230 mm long at 10 mm
  // missed the bore's volume by 0.53 %, limit 0.51 %; at twice the curved size 0.32 %, at
  // the curved size 0.25 % but with 14 % more triangles on the default bore, which the DEM
  // pays for: docs/geometry.md).
  std::unordered_set<long long> flat, lines_on_curved;
  const auto key = [](int dim, int tag) { return dim * 1000000LL + tag; };
  gmsh::vectorpair surfaces, curves;
  gmsh::model::getEntities(surfaces, 2);
  gmsh::model::getEntities(curves, 1);
  for (const auto& [dim, tag] : surfaces) {
    std::string type;
    gmsh::model::getType(dim, tag, type);
    if (type == "Plane") flat.insert(key(dim, tag));
  }
  for (const auto& [dim, tag] : curves) {
    std::string type;
    gmsh::model::getType(dim, tag, type);
    if (type != "Line") continue;
    std::vector<int> faces, ends;
    gmsh::model::getAdjacencies(dim, tag, faces, ends);
    const bool between_planes =
        std::all_of(faces.begin(), faces.end(), [&](int face) { return flat.contains(key(2, face)); });
    (between_planes ? flat : lines_on_curved).insert(key(dim, tag));
  }
  // gmsh's Delaunay mesher overshoots its target edge length now and then (up to ~50 %);
  // aim a little below the bound; mesh::split_long_edges() then enforces it exactly.
  const double target = max_size_mm / kSizeOvershoot;
  const double n = points_per_circle;
  gmsh::model::mesh::setSizeCallback(
      [flat, lines_on_curved, key, target, n](int dim, int tag, double x, double y, double) {
        if (flat.contains(key(dim, tag))) return target;
        const double rho = std::hypot(x, y);
        const double factor = lines_on_curved.contains(key(dim, tag)) ? kLineOnCurvedFaceFactor : 1.0;
        return std::clamp(factor * 2 * std::numbers::pi * rho / n, 0.05 * target, target);
      });
  gmsh::option::setNumber("Mesh.MeshSizeFromCurvature", 0);
  gmsh::option::setNumber("Mesh.MeshSizeFromPoints", 0);
  gmsh::option::setNumber("Mesh.MeshSizeExtendFromBoundary", 0);
  gmsh::option::setNumber("Mesh.MeshSizeMax", target);
  gmsh::option::setNumber("Mesh.Algorithm", 5);  // Delaunay: ~2x faster than frontal here
  gmsh::model::mesh::generate(2);
}

mesh::TriangleMesh surface_triangles(const std::vector<int>& surfaces) {
  std::vector<std::size_t> node_tags;
  std::vector<double> coordinates, parametric;
  gmsh::model::mesh::getNodes(node_tags, coordinates, parametric, -1, -1, true, false);
  std::unordered_map<std::size_t, std::size_t> node_position;
  node_position.reserve(node_tags.size());
  for (std::size_t i = 0; i < node_tags.size(); ++i) node_position[node_tags[i]] = i;

  mesh::TriangleMesh result;
  std::unordered_map<std::size_t, std::uint32_t> vertex_of_node;
  const auto vertex = [&](std::size_t node) {
    const auto [it, inserted] = vertex_of_node.try_emplace(node, static_cast<std::uint32_t>(result.vertices.size()));
    if (inserted) {
      const std::size_t i = node_position.at(node);
      result.vertices.push_back(
          {coordinates[3 * i] * 1e-3, coordinates[3 * i + 1] * 1e-3, coordinates[3 * i + 2] * 1e-3});
    }
    return it->second;
  };
  for (int surface : surfaces) {
    std::vector<std::size_t> elements, nodes;
    gmsh::model::mesh::getElementsByType(2, elements, nodes, surface);  // 2 = 3-node triangle
    for (std::size_t e = 0; e < elements.size(); ++e) {
      result.triangles.push_back({vertex(nodes[3 * e]), vertex(nodes[3 * e + 1]), vertex(nodes[3 * e + 2])});
      result.patches.push_back(surface);
    }
  }
  return result;
}

void write_step(const std::filesystem::path& path, const std::string& part_name) {
  const auto temporary = path.parent_path() / (".raw-" + path.filename().string());
  gmsh::write(temporary.string());
  std::string text = core::read_text_file(temporary, "STEP");
  std::filesystem::remove(temporary);
  // The header's FILE_NAME('<path>','<time stamp>',...: fix both fields.
  const std::string key = "FILE_NAME('";
  if (const auto start = text.find(key); start != std::string::npos) {
    const auto name_end = text.find("','", start + key.size());
    const auto stamp_end = name_end == std::string::npos ? name_end : text.find('\'', name_end + 3);
    if (stamp_end != std::string::npos) {
      text.replace(start, stamp_end + 1 - start, fmt::format("FILE_NAME('{}','2000-01-01T00:00:00'", part_name));
    }
  }
  core::write_file_atomic(path, text);
}

}  // namespace designer::geometry::detail

namespace designer::geometry::detail {

void keep_only_volumes(const std::vector<int>& volumes) {
  gmsh::vectorpair kept_volumes;
  for (int v : volumes) kept_volumes.push_back({3, v});
  gmsh::vectorpair closure;
  gmsh::model::getBoundary(kept_volumes, closure, false, false, true);  // recursive: down to points
  std::set<std::pair<int, int>> keep(kept_volumes.begin(), kept_volumes.end());
  // Recursive boundaries give points only; add each volume's surfaces and curves too.
  for (const auto& volume : kept_volumes) {
    gmsh::vectorpair surfaces;
    gmsh::model::getBoundary({volume}, surfaces, false, false, false);
    for (auto [dim, tag] : surfaces) {
      keep.insert({dim, std::abs(tag)});
      gmsh::vectorpair curves;
      gmsh::model::getBoundary({{dim, std::abs(tag)}}, curves, false, false, false);
      for (auto [cdim, ctag] : curves) keep.insert({cdim, std::abs(ctag)});
    }
  }
  for (auto [dim, tag] : closure) keep.insert({dim, std::abs(tag)});
  gmsh::vectorpair remove;
  for (int dim = 3; dim >= 0; --dim) {
    gmsh::vectorpair entities;
    gmsh::model::getEntities(entities, dim);
    for (const auto& entity : entities) {
      if (!keep.contains(entity)) remove.push_back(entity);
    }
  }
  if (!remove.empty()) {
    gmsh::model::occ::remove(remove, false);
    gmsh::model::occ::synchronize();
  }
}

}  // namespace designer::geometry::detail
