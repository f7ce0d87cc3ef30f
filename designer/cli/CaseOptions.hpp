#pragma once
// What one conveying evaluation is besides the design: particle shape, fidelity, screw
// speed and replicate. simulate, sweep and optimize take the same flags and the same checks.

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "designer/conveying/Conveying.hpp"
#include "designer/core/Error.hpp"
#include "designer/materials/Material.hpp"
#include "designer/params/Fidelity.hpp"
#include "designer/params/Study.hpp"

namespace designer::cli {

struct CaseOptions {
  static constexpr double kRpmMin = params::kRpmMin, kRpmMax = params::kRpmMax;

  std::string shape = "sphere";
  std::string fidelity = "fast";
  double rpm = 100;
  int seed = 1;

  void add_to(CLI::App& command);

  struct Case {
    materials::Shape shape = materials::Shape::sphere;
    params::Fidelity fidelity = params::Fidelity::fast;
  };
  /// The parsed shape and fidelity; each bad flag is an issue naming it, its value and what
  /// is allowed (the Case then holds defaults and must not be used).
  [[nodiscard]] Case check(std::vector<core::Issue>& issues) const;
};

/// The --setting option (name=value changes to the fidelity's preset): one help text, `intro`
/// first, for every command that takes it.
void add_setting_option(CLI::App& command, std::vector<std::string>& settings, const std::string& intro);

/// Applies each --setting to `preset`; each bad one is an issue naming it and its range.
void apply_setting_flags(conveying::Settings& preset, const std::vector<std::string>& settings,
                         std::vector<core::Issue>& issues);

}  // namespace designer::cli
