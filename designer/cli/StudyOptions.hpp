#pragma once
// Command-line options shared by every command that works on a study: the study file, and
// flags that override its geometry. One place, so that export, simulate and sweep accept
// the same flags.

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "designer/params/Study.hpp"

namespace designer::cli {

struct StudyOptions {
  std::string study_file;              ///< empty: the built-in defaults (= sweeps/default.toml)
  std::optional<double> d_z_max_mm;    ///< --dz-max
  std::optional<double> phi_deg;       ///< --phi
  std::optional<int> grooves;          ///< --grooves
  std::optional<double> mesh_size_mm;  ///< --mesh-size
  std::vector<std::string> set;        ///< --set key=value

  void add_to(CLI::App& command);

  /// Loads the study and applies the overrides; every problem is collected into `issues`.
  [[nodiscard]] params::Study load(std::vector<core::Issue>& issues) const;
};

/// "key=value" -> {key, value}; otherwise an issue for `flag` that shows `example`.
[[nodiscard]] std::optional<std::pair<std::string, std::string>> split_assignment(const std::string& text,
                                                                                  const std::string& flag,
                                                                                  std::string_view example,
                                                                                  std::vector<core::Issue>& issues);

/// Applies --set key=value assignments to the study.
void apply_assignments(params::Study& study, const std::vector<std::string>& assignments,
                       std::vector<core::Issue>& issues);

}  // namespace designer::cli
