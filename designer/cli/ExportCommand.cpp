// designer export: study -> CAD (STEP), DEM meshes (STL + other formats), mesh report and
// the half-section drawing, for every design point of the study.

#include <fmt/format.h>

#include <chrono>
#include <memory>

#include "Commands.hpp"
#include "StudyOptions.hpp"
#include "designer/core/Error.hpp"
#include "designer/core/StagingDir.hpp"
#include "designer/core/Text.hpp"
#include "designer/geometry/FeedZoneExport.hpp"
#include "designer/report/HalfSectionDrawing.hpp"

namespace designer::cli {
namespace {

namespace fs = std::filesystem;

struct ExportArgs {
  StudyOptions study;
  std::string out;
  std::string formats = "step,stl";
  double operation_limit_s = 60;
};

// "step,stl,glb" -> what to write; issues for unknown names.
geometry::ExportOptions parse_formats(const std::string& list, std::vector<core::Issue>& issues) {
  geometry::ExportOptions options;
  options.step = false;
  options.mesh_formats.clear();
  size_t start = 0;
  for (;;) {
    const size_t comma = list.find(',', start);
    const std::string name = list.substr(start, comma - start);
    if (name == "step") {
      options.step = true;
    } else if (auto format = mesh::parse_mesh_format(name)) {
      options.mesh_formats.push_back(*format);
    } else {
      issues.push_back(
          {"--format",
           fmt::format("= {}: unknown format '{}' (allowed: step, stl, obj, ply, gltf, glb, 3mf)", list, name)});
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return options;
}

void print_summary(const geometry::ExportResult& result) {
  fmt::print("  {:<14} {:<8} {:>9} {:>16} {:>9} {:>22}  {}\n", "mesh", "kind", "triangles", "edges mm", "min angle",
             "volume vs CAD", "checks");
  for (const auto& m : result.meshes) {
    std::string volume = "-";
    for (const auto& c : m.checks) {
      if (c.name == "volume_vs_cad") {
        const auto open = c.detail.find('(');
        volume = c.detail.substr(open + 1, c.detail.find(',', open) - open - 1);
      }
    }
    fmt::print("  {:<14} {:<8} {:>9} {:>16} {:>8.1f}° {:>22}  {}\n", m.name,
               m.kind == mesh::MeshKind::solid ? "solid" : "surface", m.triangles,
               fmt::format("{:.2f}-{:.2f}", m.min_edge * 1e3, m.max_edge * 1e3), m.min_angle_deg, volume,
               m.passed() ? fmt::format("{} passed", m.checks.size()) : "FAILED");
  }
  for (const auto& v : result.volumes) {
    if (v.closed_form) {
      fmt::print("  CAD {:<10} OCC volume {:.6g} mm3, closed form {:.6g} mm3 ({:+.1e})\n", v.part, v.occ * 1e9,
                 *v.closed_form * 1e9, (v.occ - *v.closed_form) / *v.closed_form);
    }
  }
}

}  // namespace

Runner add_export_command(CLI::App& app) {
  auto args = std::make_shared<ExportArgs>();
  auto* command = app.add_subcommand("export",
                                     "write CAD solids (STEP), DEM meshes (STL, ...), the mesh report and "
                                     "the half-section drawing of a feed zone");
  args->study.add_to(*command);
  command->add_option("--out", args->out,
                      "results folder (default: results/<study name>/geometry); replaced "
                      "atomically when the export succeeds");
  command->add_option("--format", args->formats, "comma-separated: step, stl, obj, ply, gltf, glb, 3mf")
      ->capture_default_str();
  command->add_option("--op-timeout", args->operation_limit_s, "time limit of each CAD operation, s")
      ->capture_default_str();
  command->footer(
      "Geometry parameters and their defaults (all documented choices of docs/physics.md): run 'designer params'.\n"
      "Every design point of the study's [sweep] is exported into its own sub-folder.");

  return [args]() {
    std::vector<core::Issue> issues;
    params::Study study = args->study.load(issues);
    auto options = parse_formats(args->formats, issues);
    if (!(args->operation_limit_s > 0)) {
      issues.push_back({"--op-timeout", fmt::format("= {}: must be > 0 s", args->operation_limit_s)});
    }
    if (issues.empty()) {
      const auto design_issues = params::validate_study(study);
      issues.insert(issues.end(), design_issues.begin(), design_issues.end());
    }
    if (!issues.empty()) throw core::InputError(std::move(issues));
    options.operation_limit_s = args->operation_limit_s;

    const fs::path out = args->out.empty() ? fs::path("results") / study.name / "geometry" : fs::path(args->out);
    const auto points = params::design_points(study);
    core::StagingDir staging(out);
    fmt::print("designer export: study '{}', {} design point{} -> {}\n", study.name, points.size(),
               points.size() == 1 ? "" : "s", out.string());
    core::write_file_atomic(staging.path() / "study.toml", params::dump_study(study));
    for (size_t i = 0; i < points.size(); ++i) {
      const auto& point = points[i];
      const fs::path dir = points.size() == 1 ? staging.path() : staging.path() / point.label;
      fs::create_directories(dir);
      if (points.size() > 1) {
        params::Study single = study;
        single.geometry = point.spec;
        single.sweep.clear();
        core::write_file_atomic(dir / "params.toml", params::dump_study(single));
      }
      fmt::print("[{}/{}] {} ...\n", i + 1, points.size(), point.label);
      std::fflush(stdout);
      const auto start = std::chrono::steady_clock::now();
      const auto result = geometry::export_feed_zone(point.spec, options, dir);
      core::write_file_atomic(dir / "half_section.svg",
                              report::half_section_svg(point.spec, fmt::format("{} — {}", study.name, point.label)));
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::string workers;
      for (const auto& w : result.workers) workers += fmt::format(", {} {:.1f} s", w.name, w.wall_s);
      fmt::print("[{}/{}] {} done in {:.1f} s (workers in parallel{})\n", i + 1, points.size(), point.label, wall,
                 workers);
      print_summary(result);
    }
    staging.commit();
    fmt::print("wrote {}\n", out.string());
    return 0;
  };
}

}  // namespace designer::cli
