#include "StudyOptions.hpp"

#include <fmt/format.h>

#include "designer/core/Text.hpp"

namespace designer::cli {

void StudyOptions::add_to(CLI::App& command) {
  command.add_option("--study", study_file,
                     "study file (TOML); default: the built-in default study, "
                     "identical to sweeps/default.toml");
  command.add_option("--dz-max", d_z_max_mm, "override barrel.d_z_max_mm: filling-zone diameter, mm");
  command.add_option("--phi", phi_deg, "override barrel.phi_z_deg: cone half-angle, degrees");
  command.add_option("--grooves", grooves, "override barrel.grooves.count (0 = smooth)");
  command.add_option("--mesh-size", mesh_size_mm, "override mesh.max_size_mm: largest DEM triangle edge, mm");
  command.add_option("--set", set, "override any parameter: --set screw.pitch_mm=30 (see designer params)");
}

params::Study StudyOptions::load(std::vector<core::Issue>& issues) const {
  params::Study study;
  if (!study_file.empty()) {
    try {
      study = params::load_study(study_file);
    } catch (const core::InputError& error) {
      issues.insert(issues.end(), error.issues().begin(), error.issues().end());
      return study;
    }
  }
  const auto apply = [&](const char* key, const char* flag, auto value) {
    if (value) params::set_parameter(study, key, core::format_number(double(*value)), flag, issues);
  };
  apply("barrel.d_z_max_mm", "--dz-max", d_z_max_mm);
  apply("barrel.phi_z_deg", "--phi", phi_deg);
  apply("barrel.grooves.count", "--grooves", grooves);
  apply("mesh.max_size_mm", "--mesh-size", mesh_size_mm);
  apply_assignments(study, set, issues);
  return study;
}

std::optional<std::pair<std::string, std::string>> split_assignment(const std::string& text, const std::string& flag,
                                                                    std::string_view example,
                                                                    std::vector<core::Issue>& issues) {
  const auto equals = text.find('=');
  if (equals == std::string::npos || equals == 0) {
    issues.push_back({flag, fmt::format("= {}: expected {}", text, example)});
    return std::nullopt;
  }
  return std::pair{text.substr(0, equals), text.substr(equals + 1)};
}

void apply_assignments(params::Study& study, const std::vector<std::string>& assignments,
                       std::vector<core::Issue>& issues) {
  for (const auto& assignment : assignments) {
    if (const auto kv = split_assignment(assignment, "--set", "key=value, e.g. screw.pitch_mm=30", issues)) {
      params::set_parameter(study, kv->first, kv->second, "--set " + kv->first, issues);
    }
  }
}

}  // namespace designer::cli
