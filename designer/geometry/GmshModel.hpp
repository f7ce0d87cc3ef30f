#pragma once
// Private to the geometry module: the few gmsh calls we need, with gmsh's types and its
// std::string exceptions kept inside GmshModel.cpp. Lengths at this interface are in mm,
// the CAD unit of our STEP files; meshes come out in m.

#include <array>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "designer/mesh/TriangleMesh.hpp"

namespace designer::geometry::detail {

/// gmsh is one global state per process: one session, created in each worker.
class GmshSession {
 public:
  GmshSession();
  ~GmshSession();
  GmshSession(const GmshSession&) = delete;
  GmshSession& operator=(const GmshSession&) = delete;
};

/// Starts a new, empty model and makes it current.
void new_model(const std::string& name);

/// Surfaces bounding a volume (tags).
[[nodiscard]] std::vector<int> boundary_surfaces(int volume);

/// {xmin, ymin, zmin, xmax, ymax, zmax} of an entity, mm.
[[nodiscard]] std::array<double, 6> bounding_box(int dim, int tag);

/// Volume of an OCC solid from its mass properties, mm³.
[[nodiscard]] double occ_volume(int volume);

/// 2-D mesh of every surface in the current model: longest edge about `max_size_mm`,
/// curved faces refined to `points_per_circle` edges per full turn around the z axis.
void mesh_surfaces(double max_size_mm, int points_per_circle);

/// Triangles of these surfaces as one mesh with shared vertices, in m; patches = surface tags.
[[nodiscard]] mesh::TriangleMesh surface_triangles(const std::vector<int>& surfaces);

/// Writes the current model as STEP, with the header's file name and time stamp fixed so
/// that equal geometry gives equal files (and no absolute paths leak into them).
void write_step(const std::filesystem::path& path, const std::string& part_name);

}  // namespace designer::geometry::detail

namespace designer::geometry::detail {

/// Removes every entity that is not one of `volumes` or part of their boundary
/// (construction points, wires, tool bodies), since gmsh writes all entities to STEP.
void keep_only_volumes(const std::vector<int>& volumes);

}  // namespace designer::geometry::detail
