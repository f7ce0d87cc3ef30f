#include "designer/geometry/FeedZoneExport.hpp"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "designer/core/Error.hpp"
#include "designer/core/Text.hpp"

namespace designer::geometry {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json point_mm(const mesh::Point& p) {
  return json::array({p[0] * 1e3, p[1] * 1e3, p[2] * 1e3});
}

json to_json(const mesh::MeshReport& r, const std::string& description, const std::string& file) {
  json checks = json::array();
  for (const auto& c : r.checks) checks.push_back({{"name", c.name}, {"passed", c.passed}, {"detail", c.detail}});
  json out = {{"name", r.name},
              {"description", description},
              {"file", file.empty() ? json(nullptr) : json(file)},
              {"kind", r.kind == mesh::MeshKind::solid ? "solid" : "surface"},
              {"triangles", r.triangles},
              {"vertices", r.vertices},
              {"min_edge_mm", r.min_edge * 1e3},
              {"max_edge_mm", r.max_edge * 1e3},
              {"min_angle_deg", r.min_angle_deg},
              {"area_mm2", r.area * 1e6},
              {"bbox_mm", {{"min", point_mm(r.bbox_min)}, {"max", point_mm(r.bbox_max)}}},
              {"checks", checks},
              {"passed", r.passed()}};
  if (r.volume) out["volume_mm3"] = *r.volume * 1e9;
  return out;
}

mesh::MeshReport report_from_json(const json& j) {
  mesh::MeshReport r;
  r.name = j.at("name");
  r.kind = j.at("kind") == "solid" ? mesh::MeshKind::solid : mesh::MeshKind::surface;
  r.triangles = j.at("triangles");
  r.vertices = j.at("vertices");
  r.min_edge = j.at("min_edge_mm").get<double>() * 1e-3;
  r.max_edge = j.at("max_edge_mm").get<double>() * 1e-3;
  r.min_angle_deg = j.at("min_angle_deg");
  r.area = j.at("area_mm2").get<double>() * 1e-6;
  if (j.contains("volume_mm3")) r.volume = j.at("volume_mm3").get<double>() * 1e-9;
  for (int k = 0; k < 3; ++k) {
    r.bbox_min[k] = j.at("bbox_mm").at("min").at(k).get<double>() * 1e-3;
    r.bbox_max[k] = j.at("bbox_mm").at("max").at(k).get<double>() * 1e-3;
  }
  for (const auto& c : j.at("checks")) r.checks.push_back({c.at("name"), c.at("passed"), c.at("detail")});
  return r;
}

json to_json(const CadVolume& v) {
  json out = {{"part", v.part}, {"occ_volume_mm3", v.occ * 1e9}};
  if (v.closed_form) {
    out["tolerance"] = v.tolerance;
    out["closed_form_volume_mm3"] = *v.closed_form * 1e9;
    out["relative_deviation"] = (v.occ - *v.closed_form) / *v.closed_form;
  }
  return out;
}

// Inside a worker: orient, check and write each mesh; leave a report fragment for the
// parent. A failed check fails the worker with the mesh's name and what failed.
void finish_part(PartOutput part, const ExportOptions& options, const fs::path& dir, const std::string& worker,
                 const core::OperationLog& log) {
  json fragment = {{"meshes", json::array()}, {"cad", json::array()}};
  std::string failures;
  for (auto& generated : part.meshes) {
    log.begin(fmt::format("check mesh {}", generated.name), options.operation_limit_s);
    if (generated.requirements.max_edge > 0) mesh::split_long_edges(generated.mesh, generated.requirements.max_edge);
    mesh::orient(generated.mesh, generated.requirements.kind);
    if (generated.requirements.faces) mesh::face_towards(generated.mesh, *generated.requirements.faces);
    const auto report = mesh::check(generated.mesh, generated.name, generated.requirements);
    log.end();
    std::string file;
    log.begin(fmt::format("write mesh {}", generated.name), options.operation_limit_s);
    if (generated.exported && report.passed()) {
      for (auto format : options.mesh_formats) {
        const fs::path path = dir / "meshes" / (generated.name + std::string(mesh::extension(format)));
        mesh::write_mesh(generated.mesh, format, generated.name, path);
        if (format == mesh::MeshFormat::stl) file = fs::relative(path, dir).string();
      }
    }
    log.end();
    if (!report.passed()) failures += (failures.empty() ? "" : "; ") + report.failures();
    fragment["meshes"].push_back(to_json(report, generated.description, file));
  }
  for (const auto& volume : part.volumes) {
    fragment["cad"].push_back(to_json(volume));
    if (volume.closed_form && std::abs(volume.occ - *volume.closed_form) > volume.tolerance * *volume.closed_form) {
      failures += (failures.empty() ? "" : "; ") +
                  fmt::format("{}: CAD volume {:.6g} mm3 differs from the closed form {:.6g} mm3 by more than {:g}",
                              volume.part, volume.occ * 1e9, *volume.closed_form * 1e9, volume.tolerance);
    }
  }
  core::write_file_atomic(dir / ".work" / (worker + ".json"), fragment.dump());
  if (!failures.empty()) throw core::DesignError(failures);
}

}  // namespace

ExportResult export_feed_zone(const params::FeedZoneSpec& spec, const ExportOptions& options, const fs::path& dir) {
  fs::create_directories(dir / "meshes");
  fs::create_directories(dir / ".work");
  if (options.step) fs::create_directories(dir / "cad");
  CadOptions cad{options.step ? dir / "cad" : fs::path(), options.operation_limit_s};

  std::vector<core::WorkerTask> tasks{
      {"barrel",
       [&](const core::OperationLog& log) {
         finish_part(build_barrel_and_hopper(spec, cad, log), options, dir, "barrel", log);
       }},
      {"screw",
       [&](const core::OperationLog& log) { finish_part(build_screw(spec, cad, log), options, dir, "screw", log); }},
  };
  ExportResult result;
  result.workers = core::run_workers(std::move(tasks), std::chrono::duration<double>(options.total_limit_s));

  json report = {{"units", {{"length", "mm"}, {"area", "mm2"}, {"volume", "mm3"}}},
                 {"mesh_max_size_mm", spec.mesh.max_size * 1e3},
                 {"points_per_circle", spec.mesh.points_per_circle},
                 {"volume_tolerance", mesh::volume_tolerance(spec.mesh.points_per_circle)},
                 {"min_angle_deg", mesh::kMinAngleDeg},
                 {"meshes", json::array()},
                 {"cad", json::array()}};
  for (const char* worker : {"barrel", "screw"}) {
    const json fragment =
        json::parse(core::read_text_file(dir / ".work" / (std::string(worker) + ".json"), "worker report"));
    for (const auto& m : fragment.at("meshes")) {
      report["meshes"].push_back(m);
      result.meshes.push_back(report_from_json(m));
    }
    for (const auto& v : fragment.at("cad")) {
      report["cad"].push_back(v);
      CadVolume volume{v.at("part"), v.at("occ_volume_mm3").get<double>() * 1e-9, std::nullopt};
      if (v.contains("closed_form_volume_mm3")) {
        volume.closed_form = v.at("closed_form_volume_mm3").get<double>() * 1e-9;
        volume.tolerance = v.at("tolerance");
      }
      result.volumes.push_back(volume);
    }
  }
  report["passed"] = true;  // any failure has thrown above
  fs::remove_all(dir / ".work");
  core::write_file_atomic(dir / "mesh_report.json", report.dump(2) + "\n");
  return result;
}

}  // namespace designer::geometry
