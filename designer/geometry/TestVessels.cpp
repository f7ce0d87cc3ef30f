#include "designer/geometry/TestVessels.hpp"

#include <gmsh.h>

#include <chrono>

#include "designer/core/Error.hpp"
#include "designer/core/Text.hpp"
#include "designer/core/Workers.hpp"
#include "designer/geometry/GmshModel.hpp"
#include "designer/mesh/MeshFiles.hpp"

namespace designer::geometry {

mesh::MeshReport export_die(double radius, double max_edge, const std::filesystem::path& path) {
  const mesh::MeshRequirements requirements{mesh::MeshKind::surface, max_edge, std::nullopt, std::nullopt};
  // gmsh in a worker process, like all CAD work: its global state and output stay there.
  core::run_workers({{"die",
                      [&](const core::OperationLog& log) {
                        log.run("mesh die", 30, [&] {
                          detail::GmshSession session;
                          detail::new_model("die");
                          const double r_mm = radius * 1e3;
                          const int disk = gmsh::model::occ::addDisk(0, 0, 0, r_mm, r_mm);
                          gmsh::model::occ::synchronize();
                          detail::mesh_surfaces(max_edge * 1e3, 48);
                          auto die = detail::surface_triangles({disk});
                          mesh::split_long_edges(die, max_edge);
                          mesh::orient(die, mesh::MeshKind::surface);
                          const auto report = mesh::check(die, "die", requirements);
                          if (!report.passed()) throw core::DesignError(report.failures());
                          mesh::write_mesh(die, mesh::MeshFormat::stl, "die", path);
                        });
                      }}},
                    std::chrono::seconds(60));
  return mesh::check(mesh::read_mesh(path), "die", requirements);
}

}  // namespace designer::geometry
