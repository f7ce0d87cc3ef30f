#include "CaseOptions.hpp"

#include <fmt/format.h>

#include "designer/core/Text.hpp"

namespace designer::cli {

void CaseOptions::add_to(CLI::App& command) {
  command.add_option("--shape", shape, "sphere | superquadric (default sphere)");
  command.add_option("--fidelity", fidelity, "smoke | fast | paper (default fast; docs/conveying.md)");
  command.add_option("--rpm", rpm, "screw speed, 1/min (default 100, the paper's)");
  command.add_option("--seed", seed, "replicate number: every random seed derives from it (default 1)");
}

void add_setting_option(CLI::App& command, std::vector<std::string>& settings, const std::string& intro) {
  std::string help = intro;
  for (const auto& line : conveying::setting_help()) help += "\n  " + line;
  command.add_option("--setting", settings, help)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

void apply_setting_flags(conveying::Settings& preset, const std::vector<std::string>& settings,
                         std::vector<core::Issue>& issues) {
  for (const auto& assignment : settings) {
    if (auto problem = conveying::apply_setting(preset, assignment); !problem.empty()) {
      issues.push_back({"--setting", std::move(problem)});
    }
  }
  if (auto problem = conveying::settings_problem(preset); !problem.empty()) {
    issues.push_back({"--setting", std::move(problem)});
  }
}

CaseOptions::Case CaseOptions::check(std::vector<core::Issue>& issues) const {
  Case out;
  if (const auto parsed = materials::parse_shape(shape)) {
    out.shape = *parsed;
  } else {
    issues.push_back({"--shape", fmt::format("= {}: unknown shape (allowed: sphere, superquadric)", shape)});
  }
  if (const auto parsed = params::parse_fidelity(fidelity)) {
    out.fidelity = *parsed;
  } else {
    issues.push_back({"--fidelity", fmt::format("= {}: unknown fidelity (allowed: smoke, fast, paper)", fidelity)});
  }
  if (!(rpm >= kRpmMin && rpm <= kRpmMax)) {
    issues.push_back({"--rpm", fmt::format("= {}: must be in {}..{} 1/min", core::format_number(rpm),
                                           core::format_number(kRpmMin), core::format_number(kRpmMax))});
  }
  if (seed < 1 || seed > 100000) issues.push_back({"--seed", fmt::format("= {}: must be in 1..100000", seed)});
  return out;
}

}  // namespace designer::cli
