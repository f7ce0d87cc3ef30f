#pragma once
// parameters -> CAD solids (STEP) and checked meshes (STL and other formats) in one folder.
// The barrel/hopper and the screw are built in parallel worker processes under a watchdog.

#include <filesystem>
#include <vector>

#include "designer/core/Workers.hpp"
#include "designer/geometry/FeedZoneCad.hpp"
#include "designer/mesh/MeshChecks.hpp"
#include "designer/mesh/MeshFiles.hpp"
#include "designer/params/FeedZoneSpec.hpp"

namespace designer::geometry {

struct ExportOptions {
  bool step = true;                                                   ///< write cad/<part>.step
  std::vector<mesh::MeshFormat> mesh_formats{mesh::MeshFormat::stl};  ///< meshes/<name>.<ext>
  double operation_limit_s = 60;                                      ///< per OCC operation
  double total_limit_s = 900;                                         ///< per worker, all operations together
};

struct ExportResult {
  std::vector<mesh::MeshReport> meshes;
  std::vector<CadVolume> volumes;
  std::vector<core::WorkerResult> workers;
};

/// Builds, checks and writes everything into `dir` (which must exist): cad/*.step,
/// meshes/*.<format>, mesh_report.json. Throws core::DesignError naming the mesh and the
/// check that failed, or the CAD operation that failed or hung.
ExportResult export_feed_zone(const params::FeedZoneSpec& spec, const ExportOptions& options,
                              const std::filesystem::path& dir);

}  // namespace designer::geometry
