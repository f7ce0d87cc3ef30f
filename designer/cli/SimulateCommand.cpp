// designer simulate: one conveying evaluation (a design, a material, a screw speed) and its
// specific throughput with a 95 % confidence interval (docs/conveying.md).

#include <fmt/format.h>

#include <memory>

#include "Commands.hpp"
#include "StudyOptions.hpp"
#include "designer/conveying/Conveying.hpp"
#include "designer/core/Error.hpp"
#include "designer/core/Interrupt.hpp"
#include "designer/core/Text.hpp"
#include "designer/dem/Engine.hpp"

namespace designer::cli {
namespace {

namespace fs = std::filesystem;

struct SimulateArgs {
  StudyOptions study;
  std::string material;
  std::string shape = "sphere";
  std::string fidelity = "fast";
  std::string out;  // default results/<study name>
  std::string library;
  double rpm = 100;
  int seed = 1;
  int ranks = 1;
  double timeout_s = 0;  // 0: the fidelity's default
};

constexpr double kRpmMin = 10, kRpmMax = 300;

}  // namespace

Runner add_simulate_command(CLI::App& app) {
  auto* command = app.add_subcommand(
      "simulate", "one conveying simulation: m_rev (g/rev) with its 95 % interval for one design and material");
  auto args = std::make_shared<SimulateArgs>();
  args->study.add_to(*command);
  command->add_option("--material", args->material, "material name (see designer materials)")->required();
  command->add_option("--shape", args->shape, "sphere | superquadric (default sphere)");
  command->add_option("--fidelity", args->fidelity, "smoke | fast | paper (default fast; docs/conveying.md)");
  command->add_option("--rpm", args->rpm, "screw speed, 1/min (default 100, the paper's)");
  command->add_option("--seed", args->seed, "replicate number: every random seed derives from it (default 1)");
  command->add_option("--ranks", args->ranks, "MPI ranks (default 1)");
  command->add_option("--timeout", args->timeout_s,
                      "wall-clock limit of the run, s (default 30 min smoke, 3 h fast, 14 days paper)");
  command->add_option("--out", args->out, "results folder (default results/<study name>)");
  command->add_option("--library", args->library, "material folder (default: $DESIGNER_MATERIALS or materials/)");

  return [args] {
    std::vector<core::Issue> issues;
    const auto study = args->study.load(issues);
    conveying::Request request;
    request.design = study.geometry;
    if (const auto shape = materials::parse_shape(args->shape)) {
      request.shape = *shape;
    } else {
      issues.push_back({"--shape", fmt::format("= {}: unknown shape (allowed: sphere, superquadric)", args->shape)});
    }
    const auto fidelity = params::parse_fidelity(args->fidelity);
    if (fidelity) {
      request.settings = conveying::settings_for(*fidelity);
    } else {
      issues.push_back(
          {"--fidelity", fmt::format("= {}: unknown fidelity (allowed: smoke, fast, paper)", args->fidelity)});
    }
    if (!(args->rpm >= kRpmMin && args->rpm <= kRpmMax)) {
      issues.push_back({"--rpm", fmt::format("= {}: must be in {}..{} 1/min", core::format_number(args->rpm),
                                             core::format_number(kRpmMin), core::format_number(kRpmMax))});
    }
    if (args->seed < 1 || args->seed > 100000) {
      issues.push_back({"--seed", fmt::format("= {}: must be in 1..100000", args->seed)});
    }
    if (args->ranks < 1 || args->ranks > 1024) {
      issues.push_back({"--ranks", fmt::format("= {}: must be in 1..1024", args->ranks)});
    }
    if (args->timeout_s < 0) {
      issues.push_back({"--timeout", fmt::format("= {}: must be > 0 s", core::format_number(args->timeout_s))});
    }
    if (issues.empty()) {
      // The design's own ranges (the study's base design is what simulate runs).
      const auto design_issues = params::validate_study(study);
      issues.insert(issues.end(), design_issues.begin(), design_issues.end());
    }
    if (!issues.empty()) throw core::InputError(std::move(issues));
    request.material = materials::find_material(
        args->library.empty() ? materials::default_library() : fs::path(args->library), args->material);
    request.rpm = args->rpm;
    request.seed = args->seed;

    conveying::Context context;
    context.out = args->out.empty() ? fs::path("results") / study.name : fs::path(args->out);
    context.run.engine = dem::default_engine_path();
    context.run.ranks = args->ranks;
    // Default limits: far beyond a normal run of the preset (the preset's revolution limit
    // ends it), so that only a hung engine meets them.
    const double default_timeout = *fidelity == params::Fidelity::smoke  ? 1800.0
                                   : *fidelity == params::Fidelity::fast ? 3 * 3600.0
                                                                         : 14 * 86400.0;
    context.run.timeout_s = args->timeout_s > 0 ? args->timeout_s : default_timeout;
    context.command_line = command_line();
    context.say = [](const std::string& line) {
      fmt::print("{}\n", line);
      std::fflush(stdout);
    };
    fmt::print("designer simulate: study '{}', {} ({}), {} fidelity, {} rpm, seed {}, {} rank{}\n", study.name,
               request.material.name, materials::shape_name(request.shape), args->fidelity,
               core::format_number(request.rpm), request.seed, args->ranks, args->ranks == 1 ? "" : "s");
    core::install_interrupt_handler();
    conveying::Result r;
    try {
      r = conveying::simulate(request, context);
    } catch (const core::Interrupted&) {
      fmt::print(stderr, "\ndesigner: interrupted; the unfinished run is discarded, finished runs are kept\n");
      return 130;
    }
    const double period = 60 / request.rpm;
    if (r.status == conveying::Status::ok) {
      fmt::print("m_rev       {:.3f} ± {:.3f} g/rev (95 % interval, ±{:.1f} %, {} batches){}\n", r.m_rev * 1e3,
                 r.m_rev_half_width * 1e3, 100 * r.m_rev_half_width / r.m_rev, r.estimate.batches,
                 r.ci_target_met ? "" : "  [wider than the target]");
      fmt::print("mass flow   {:.2f} kg/h at {} rpm\n", r.mass_flow * 3600, core::format_number(request.rpm));
      fmt::print("eta         {:.3f} (m_rev over bulk density x free channel area x lead)\n", r.eta);
      fmt::print("window      revolutions {:.2f} to {:.2f} (steady state from the data, MSER-5)\n", r.window_start_rev,
                 r.window_end_rev);
      fmt::print("particles   {:.0f} in the domain (mean over the window)\n", r.particles);
    } else {
      fmt::print("status      {}: {}\n", conveying::status_name(r.status), r.reason);
    }
    fmt::print("simulated   {:.2f} s = {:.2f} revolutions of {:.3f} s\n", r.simulated_time, r.revolutions, period);
    fmt::print("wall time   {:.1f} s, of which LIGGGHTS {:.1f} s ({:.2e} particle-steps/s){}\n", r.total_wall_s,
               r.engine_wall_s, r.engine_wall_s > 0 ? r.particle_steps / r.engine_wall_s : 0.0,
               r.reused ? "  [re-used: finished before]" : "");
    fmt::print("results     {}/ (metrics.json, throughput.csv, throughput.svg, provenance.json, log.liggghts)\n",
               r.folder.string());
    return r.status == conveying::Status::ok ? 0 : static_cast<int>(core::ExitCode::design_failed);
  };
}

}  // namespace designer::cli
