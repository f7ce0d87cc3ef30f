// designer sweep / status / report: a parameter study over the feed-zone geometry, what it
// has done so far, and its report (docs/sweep.md).

#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <map>
#include <memory>
#include <regex>

#include "Commands.hpp"
#include "designer/core/Error.hpp"
#include "designer/core/Interrupt.hpp"
#include "designer/core/Text.hpp"
#include "designer/params/Parameters.hpp"
#include "designer/params/Range.hpp"
#include "designer/params/Validate.hpp"
#include "designer/study/Results.hpp"
#include "designer/study/StudyLock.hpp"
#include "designer/study/Sweep.hpp"
#include "designer/study/SweepReport.hpp"

namespace designer::cli {
namespace {

namespace fs = std::filesystem;

struct SweepArgs {
  std::string study_file;
  std::string phi, dz_max, grooves;  // range specs
  std::vector<std::string> vary;     // key=range
  std::vector<std::string> set;      // key=value
  std::string materials;             // a,b (default: the study's)
  std::string shape = "sphere";
  std::string fidelity = "fast";
  std::string backend = "local";
  std::string partition;
  std::string out;
  std::string library;
  double rpm = 100;
  int seed = 1;
  int ranks = 1;
  int jobs = 0;  // 0: as many as the cores allow
  double timeout_s = 0;
  bool no_report = false;
};

constexpr double kRpmMin = 10, kRpmMax = 300;

fs::path self_executable() {
  std::error_code ec;
  const auto path = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path("designer") : path;
}

// A range flag becomes the sweep axis of its key (replacing the file's axis of that key).
void add_axis(params::Study& study, const std::string& key, const std::string& spec, const std::string& flag,
              std::vector<core::Issue>& issues) {
  const auto* info = params::find_parameter(key);
  if (info == nullptr) {
    issues.push_back({flag, fmt::format("unknown parameter '{}' (see designer params)", key)});
    return;
  }
  std::vector<double> values;
  try {
    values = params::parse_range(spec, flag);
  } catch (const core::InputError& error) {
    issues.insert(issues.end(), error.issues().begin(), error.issues().end());
    return;
  }
  // Each value must be of the key's type (a whole groove count, say): checked as a flag would be.
  for (double value : values) {
    params::Study scratch = study;
    const size_t before = issues.size();
    params::set_parameter(scratch, key, core::format_number(value), flag, issues);
    if (issues.size() != before) return;
  }
  for (size_t i = 0; i < values.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      if (values[i] == values[j]) {
        issues.push_back({flag, fmt::format("= {}: {} is listed twice (each design point once)", spec,
                                            core::format_number(values[i]))});
        return;
      }
    }
  }
  std::erase_if(study.sweep, [&](const params::SweepAxis& axis) { return axis.key == key; });
  study.sweep.push_back({key, values});
  study.origin["sweep." + key] = flag;
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = text.find(',', start);
    std::string word = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    while (!word.empty() && word.front() == ' ') word.erase(0, 1);
    while (!word.empty() && word.back() == ' ') word.pop_back();
    if (!word.empty()) out.push_back(word);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

void say_line(const std::string& line) {
  fmt::print("{}\n", line);
  std::fflush(stdout);
}

fs::path results_folder(const std::string& text) {
  const fs::path out(text);
  if (!fs::exists(out / "sweep.json")) {
    throw core::InputError(text, "is not a sweep's results folder (no sweep.json; run designer sweep first)");
  }
  return out;
}

}  // namespace

Runner add_sweep_command(CLI::App& app) {
  auto* command = app.add_subcommand(
      "sweep", "a parameter study: m_rev of virgin and regrind over a grid of designs, R, and a report");
  auto args = std::make_shared<SweepArgs>();
  // A flag given twice counts once, the last time (a script can append an override).
  command->option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  command->add_option("--study", args->study_file,
                      "study file (TOML); default: the built-in default study, identical to sweeps/default.toml");
  const std::string ranges = " (a:b = 5 points, a:b:step, a:b@n, or x,y,z; the last one given counts)";
  command->add_option("--phi", args->phi, "sweep barrel.phi_z_deg, the cone half-angle in degrees" + ranges)
      ->take_last();
  command->add_option("--dz-max", args->dz_max, "sweep barrel.d_z_max_mm, the filling-zone diameter in mm" + ranges)
      ->take_last();
  command->add_option("--grooves", args->grooves, "sweep barrel.grooves.count" + ranges);
  command->add_option("--vary", args->vary, "sweep any parameter: --vary screw.pitch_mm=30:40:5 (repeatable)")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  command->add_option("--set", args->set, "fix any parameter: --set screw.pitch_mm=30 (see designer params)")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  command->add_option("--materials", args->materials,
                      "materials to evaluate at every design point, comma-separated (default: the study's, "
                      "pe-hd-virgin,pe-hd-regrind)");
  command->add_option("--shape", args->shape, "sphere | superquadric (default sphere)");
  command->add_option("--fidelity", args->fidelity, "smoke | fast | paper (default fast; docs/conveying.md)");
  command->add_option("--rpm", args->rpm, "screw speed, 1/min (default 100)");
  command->add_option("--seed", args->seed, "replicate number (default 1)");
  command->add_option("--ranks", args->ranks, "MPI ranks per evaluation (default 1)");
  command->add_option("--jobs", args->jobs, "evaluations at once (default: cores / ranks on this machine)");
  command->add_option("--backend", args->backend, "local | slurm (default local)");
  command->add_option("--partition", args->partition, "SLURM partition (default: the cluster's default)");
  command->add_option("--timeout", args->timeout_s, "wall-clock limit per evaluation, s (default by fidelity)");
  command->add_option("--out", args->out, "results folder (default results/<study name>)");
  command->add_option("--library", args->library, "material folder (default: $DESIGNER_MATERIALS or materials/)");
  command->add_flag("--no-report", args->no_report, "do not build the report at the end");

  return [args] {
    std::vector<core::Issue> issues;
    params::Study study;
    if (!args->study_file.empty()) study = params::load_study(args->study_file);
    for (const auto& assignment : args->set) {
      const auto equals = assignment.find('=');
      if (equals == std::string::npos) {
        issues.push_back({"--set", "= " + assignment + ": expected key=value"});
        continue;
      }
      params::set_parameter(study, assignment.substr(0, equals), assignment.substr(equals + 1),
                            "--set " + assignment.substr(0, equals), issues);
    }
    if (!args->phi.empty()) add_axis(study, "barrel.phi_z_deg", args->phi, "--phi", issues);
    if (!args->dz_max.empty()) add_axis(study, "barrel.d_z_max_mm", args->dz_max, "--dz-max", issues);
    if (!args->grooves.empty()) add_axis(study, "barrel.grooves.count", args->grooves, "--grooves", issues);
    for (const auto& assignment : args->vary) {
      const auto equals = assignment.find('=');
      if (equals == std::string::npos) {
        issues.push_back({"--vary", "= " + assignment + ": expected key=range, e.g. screw.pitch_mm=30:40:5"});
        continue;
      }
      add_axis(study, assignment.substr(0, equals), assignment.substr(equals + 1),
               "--vary " + assignment.substr(0, equals), issues);
    }
    if (!args->materials.empty()) {
      study.materials = split_list(args->materials);
      if (study.materials.empty()) issues.push_back({"--materials", "= " + args->materials + ": names no material"});
      for (size_t i = 0; i < study.materials.size(); ++i) {
        const auto& name = study.materials[i];
        if (!std::regex_match(name, std::regex("[a-z0-9][a-z0-9_-]{0,63}"))) {
          issues.push_back({"--materials", fmt::format("= {}: '{}' is not a material name (a-z, 0-9, _ and -; see "
                                                       "designer materials)",
                                                       args->materials, name)});
        } else if (std::find(study.materials.begin(), study.materials.begin() + long(i), name) !=
                   study.materials.begin() + long(i)) {
          issues.push_back({"--materials", fmt::format("= {}: '{}' is listed twice", args->materials, name)});
        }
      }
    }

    study::SweepSetup setup;
    if (const auto shape = materials::parse_shape(args->shape)) {
      setup.shape = *shape;
    } else {
      issues.push_back({"--shape", fmt::format("= {}: unknown shape (allowed: sphere, superquadric)", args->shape)});
    }
    if (const auto fidelity = params::parse_fidelity(args->fidelity)) {
      setup.fidelity = *fidelity;
    } else {
      issues.push_back(
          {"--fidelity", fmt::format("= {}: unknown fidelity (allowed: smoke, fast, paper)", args->fidelity)});
    }
    if (!(args->rpm >= kRpmMin && args->rpm <= kRpmMax)) {
      issues.push_back({"--rpm", fmt::format("= {}: must be in {}..{} 1/min", core::format_number(args->rpm),
                                             core::format_number(kRpmMin), core::format_number(kRpmMax))});
    }
    if (args->seed < 1 || args->seed > 100000)
      issues.push_back({"--seed", fmt::format("= {}: must be in 1..100000", args->seed)});
    constexpr double kTimeoutMax = 30 * 86400.0;
    if (!(args->timeout_s >= 0 && args->timeout_s <= kTimeoutMax)) {
      issues.push_back(
          {"--timeout", fmt::format("= {}: must be in 1..{} s (0 or absent: the fidelity's default)",
                                    core::format_number(args->timeout_s), core::format_number(kTimeoutMax))});
    }
    const int cores = jobs::available_cores();
    if (args->backend == "local") {
      if (args->ranks < 1 || args->ranks > cores) {
        issues.push_back(
            {"--ranks", fmt::format("= {}: must be in 1..{} (the cores of this machine)", args->ranks, cores)});
      } else {
        const int most = cores / args->ranks;
        if (args->jobs == 0) args->jobs = most;
        if (args->jobs < 1 || args->jobs > most) {
          issues.push_back({"--jobs", fmt::format("= {}: with --ranks {} this machine's {} cores allow 1..{} "
                                                  "evaluations at once",
                                                  args->jobs, args->ranks, cores, most)});
        }
      }
      if (!args->partition.empty()) {
        issues.push_back({"--partition", fmt::format("= {}: only for --backend slurm", args->partition)});
      }
    } else if (args->backend == "slurm") {
      if (args->ranks < 1 || args->ranks > 1024)
        issues.push_back({"--ranks", fmt::format("= {}: must be in 1..1024", args->ranks)});
      if (args->jobs == 0) args->jobs = 64;
      if (args->jobs < 1 || args->jobs > 10000)
        issues.push_back({"--jobs", fmt::format("= {}: must be in 1..10000", args->jobs)});
    } else {
      issues.push_back({"--backend", fmt::format("= {}: unknown backend (allowed: local, slurm)", args->backend)});
    }
    if (issues.empty()) {
      const auto design_issues = params::validate_study(study);
      issues.insert(issues.end(), design_issues.begin(), design_issues.end());
    }
    if (!issues.empty()) throw core::InputError(std::move(issues));

    setup.library = args->library.empty() ? materials::default_library() : fs::path(args->library);
    for (const auto& name : study.materials) {
      try {
        setup.materials.push_back(materials::find_material(setup.library, name));
      } catch (const core::InputError& error) {
        for (auto issue : error.issues()) {
          issue.where = args->materials.empty() ? "study.materials" : "--materials";
          issues.push_back(std::move(issue));
        }
      }
    }
    // R pairs one virgin with one regrind material per polymer.
    std::map<std::pair<std::string, std::string>, std::string> by_form;
    for (const auto& material : setup.materials) {
      auto& other = by_form[{material.polymer, material.form}];
      if (!other.empty()) {
        issues.push_back({args->materials.empty() ? "study.materials" : "--materials",
                          fmt::format("{} and {} are both {} {}: R = regrind / virgin would be ambiguous", other,
                                      material.name, material.polymer, material.form)});
      }
      other = material.name;
    }
    std::unique_ptr<jobs::Backend> backend;
    if (issues.empty() && args->backend == "slurm") {
      try {
        jobs::SlurmOptions options;
        options.state_dir =
            fs::absolute(args->out.empty() ? fs::path("results") / study.name : fs::path(args->out)) / "slurm";
        options.max_jobs = args->jobs;
        options.partition = args->partition;
        backend = jobs::slurm_backend(options);
      } catch (const std::runtime_error& error) {
        issues.push_back({"--backend", fmt::format("= slurm: {}", error.what())});
      }
    }
    if (!issues.empty()) throw core::InputError(std::move(issues));
    if (!backend) backend = jobs::local_backend(args->jobs, cores);

    setup.study = study;
    setup.rpm = args->rpm;
    setup.seed = args->seed;
    setup.ranks = args->ranks;
    setup.jobs = args->jobs;
    setup.backend = args->backend;
    setup.timeout_s = args->timeout_s;
    setup.out = args->out.empty() ? fs::path("results") / study.name : fs::path(args->out);
    setup.designer = self_executable();
    setup.command_line = command_line();

    const study::StudyLock lock(setup.out);  // before anything is written
    size_t points = 1;
    for (const auto& axis : study.sweep) points *= axis.values.size();
    fmt::print(
        "designer sweep: study '{}', {} design point{} x {} material{}, {} fidelity, {} particles, {} rpm -> {}/\n",
        study.name, points, points == 1 ? "" : "s", setup.materials.size(), setup.materials.size() == 1 ? "" : "s",
        args->fidelity, args->shape, core::format_number(args->rpm), setup.out.string());
    for (const auto& axis : study.sweep) {
      std::string values;
      for (double v : axis.values) {
        if (!values.empty()) values += ", ";
        values += core::format_number(v);
      }
      fmt::print("  {} = {}\n", axis.key, values);
    }
    std::fflush(stdout);
    core::install_interrupt_handler();
    study::SweepSummary summary;
    study::Plan plan;
    try {
      plan = study::plan_sweep(setup, say_line);
      summary = study::run_sweep(plan, *backend, say_line);
    } catch (const core::Interrupted&) {
      fmt::print(stderr,
                 "\ndesigner: interrupted; finished evaluations are kept. Run the same command again to go on.\n");
      return 130;
    }
    const auto rows = study::table(plan);
    size_t without = 0;
    for (const auto& row : rows) without += row.outcome.has_value() ? 0 : 1;
    fmt::print(
        "sweep done in {:.0f} s: {} evaluations ({} finished before, {} ran now, {} failed now), {} without a "
        "value\n",
        summary.wall_s, summary.total, summary.finished_before, summary.ran, summary.failed, without);
    for (const auto& c : study::r_crossings(plan, rows)) {
      fmt::print("R = 1 for {} at {} = {:.2f} ± {:.2f} (95 %)\n", c.polymer, plan.axes[0].key, c.x, c.half_width);
    }
    fmt::print("table: {}\n", (setup.out / "evaluations.csv").string());
    if (!args->no_report) (void)study::write_sweep_report(plan, say_line);
    return without == 0 ? 0 : static_cast<int>(core::ExitCode::design_failed);
  };
}

Runner add_status_command(CLI::App& app) {
  auto* command = app.add_subcommand("status", "what a sweep has done: finished, running, failed, waiting, and ETA");
  auto folder = std::make_shared<std::string>();
  command->add_option("folder", *folder, "the sweep's results folder, e.g. results/default")->required();
  return [folder] {
    const auto plan = study::load_plan(results_folder(*folder));
    const auto rows = study::table(plan);
    const auto holder = study::StudyLock::holder(plan.out);
    size_t ok = 0, without = 0, running = 0, waiting = 0;
    double mean = 0;
    size_t timed = 0;
    std::vector<std::string> lines;
    for (const auto& row : rows) {
      const auto& e = row.evaluation;
      std::string state = row.outcome.status;
      if (state == "pending" || state == "failed") {
        // Running: a live staging folder of its run (local), or a SLURM job without an exit record.
        bool live = false;
        const fs::path runs = plan.out / "runs";
        const std::string prefix = "." + e.run_folder.filename().string() + ".partial-";
        std::error_code ec;
        for (const auto& entry : fs::directory_iterator(runs, ec)) {
          const std::string name = entry.path().filename().string();
          if (!e.run_folder.empty() && name.starts_with(prefix)) {
            const long pid = std::strtol(name.c_str() + prefix.size(), nullptr, 10);
            live = live || (pid > 0 && ::kill(static_cast<pid_t>(pid), 0) == 0);
          }
        }
        const fs::path slurm = plan.out / "slurm";
        const std::string key = study::job_key(e);
        if (fs::exists(slurm / (key + ".jobid")) && !fs::exists(slurm / (key + ".exit"))) {
          state = "submitted";  // a SLURM job runs on without the sweep; its next run collects it
        } else if (live && holder) {
          state = "running";
        }
      }
      if (row.outcome.has_value()) ++ok;
      if (state == "running" || state == "submitted") ++running;
      if (state == "pending") ++waiting;
      if (!row.outcome.has_value() && state != "running" && state != "pending") ++without;
      if (std::isfinite(row.outcome.total_wall_s)) mean += row.outcome.total_wall_s, ++timed;
      std::string value = row.outcome.has_value()
                              ? fmt::format("{:.3f} ± {:.3f} g/rev", row.outcome.m_rev_g, row.outcome.m_rev_ci_g)
                              : row.outcome.reason;
      if (std::isfinite(row.r)) value += fmt::format("  R {:.3f} ± {:.3f}", row.r, row.r_ci);
      lines.push_back(fmt::format("  {:<28} {:<16} {:<10} {}", e.point_label, e.material, state, value));
    }
    fmt::print("study '{}' in {}/: {} evaluations ({} fidelity, {} particles)\n", plan.study_name, plan.out.string(),
               rows.size(), plan.fidelity, plan.shape);
    fmt::print("  {} finished with a value, {} without, {} running, {} waiting\n", ok, without, running, waiting);
    if (holder) {
      std::string eta = "after the first result";
      if (timed > 0) {
        mean /= double(timed);
        const double seconds = mean * (double(waiting) + 0.5 * double(running)) /
                               std::max(1.0, double(std::min<size_t>(plan.jobs, waiting + running)));
        eta = seconds < 90 ? fmt::format("{:.0f} s", seconds) : fmt::format("{:.0f} min", seconds / 60);
      }
      fmt::print("  being written by {}; ETA {}\n", *holder, eta);
    } else if (waiting + running > 0 || without > 0) {
      fmt::print("  no sweep is running: run its command again to go on ({})\n", plan.command);
    }
    for (const auto& line : lines) fmt::print("{}\n", line);
    return 0;
  };
}

Runner add_report_command(CLI::App& app) {
  auto* command = app.add_subcommand("report", "rebuild a sweep's report from its results folder");
  auto folder = std::make_shared<std::string>();
  auto no_pdf = std::make_shared<bool>(false);
  command->add_option("folder", *folder, "the sweep's results folder, e.g. results/default")->required();
  command->add_flag("--no-pdf", *no_pdf, "skip the PDF even where Chromium is installed");
  return [folder, no_pdf] {
    const auto plan = study::load_plan(results_folder(*folder));
    (void)study::write_sweep_report(plan, say_line, !*no_pdf);
    return 0;
  };
}

}  // namespace designer::cli
