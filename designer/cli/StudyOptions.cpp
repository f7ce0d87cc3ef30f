#include "StudyOptions.hpp"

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
  for (const auto& assignment : set) {
    const auto equals = assignment.find('=');
    if (equals == std::string::npos) {
      issues.push_back({"--set", "= " + assignment + ": expected key=value"});
      continue;
    }
    params::set_parameter(study, assignment.substr(0, equals), assignment.substr(equals + 1),
                          "--set " + assignment.substr(0, equals), issues);
  }
  return study;
}

}  // namespace designer::cli
