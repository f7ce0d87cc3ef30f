#pragma once
// The options of every command that evaluates many designs (sweep, optimize): the study and
// the parameters it varies, the materials, what one evaluation is, and where the jobs run.
// One parser and one set of checks, so that both commands accept the same flags.

#include <CLI/CLI.hpp>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "CaseOptions.hpp"
#include "designer/jobs/Jobs.hpp"
#include "designer/study/Sweep.hpp"

namespace designer::cli {

struct SweepOptions {
  std::string study_file;
  std::string phi, dz_max, grooves;  // range specs
  std::vector<std::string> vary;     // key=range, or several joined by commas
  std::vector<std::string> set;      // key=value
  std::string materials;             // a,b (default: the study's)
  CaseOptions case_options;
  std::vector<std::string> settings;  // name=value changes to the fidelity's preset
  std::string backend = "local";
  std::string partition;
  std::string out;
  std::string library;
  int ranks = 1;
  int jobs = 0;  // 0: as many as the cores allow
  double timeout_s = 0;
  double checkpoint_every_s = 600;  // passed to each evaluation's designer simulate

  /// `varies` completes the help of the range flags ("sweep", "vary between the bounds of").
  void add_to(CLI::App& command, const std::string& varies);

  struct Prepared {
    study::SweepSetup setup;
    std::unique_ptr<jobs::Backend> backend;
  };
  /// Checks every flag and the study (InputError listing all problems, nothing written) and
  /// returns the setup with its backend. The results folder is not touched.
  [[nodiscard]] Prepared prepare();
};

/// The comma-separated words of `text`, trimmed, empty ones dropped.
[[nodiscard]] std::vector<std::string> split_list(const std::string& text);

/// This executable's absolute path (the jobs run it).
[[nodiscard]] std::filesystem::path self_executable();

/// Prints a progress line at once.
void say_line(const std::string& line);

}  // namespace designer::cli
