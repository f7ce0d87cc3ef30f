#pragma once
// Geometry of the calibration tests: the flat die of the compression test, a disk meshed
// with gmsh/OCC and checked like every DEM surface. (The cups are LIGGGHTS primitive walls:
// a floor plane and an endless cylinder.)

#include <filesystem>

#include "designer/mesh/MeshChecks.hpp"

namespace designer::geometry {

/// Writes a horizontal disk of `radius` (m) at z = 0 as ASCII STL (mm) to `path`, with edges
/// of at most `max_edge` (m). Throws core::DesignError if a mesh check fails.
mesh::MeshReport export_die(double radius, double max_edge, const std::filesystem::path& path);

}  // namespace designer::geometry
