// designer doctor: which engine designer will use, its version, and whether it has what
// the simulations need (superquadrics, our contact model).

#include <fmt/format.h>

#include <algorithm>

#include "Commands.hpp"
#include "designer/dem/Engine.hpp"

namespace designer::cli {

Runner add_doctor_command(CLI::App& app) {
  app.add_subcommand("doctor", "show which LIGGGHTS engine designer uses and what it supports");
  return [] {
    const auto info = dem::probe_engine(dem::default_engine_path());
    fmt::print("engine:        {}\n", info.path.string());
    if (!info.found) {
      fmt::print("status:        NOT USABLE: {}\n", info.problem);
      return 1;
    }
    fmt::print("version:       {}\n", info.version);
    fmt::print("superquadrics: {}\n", info.has_superquadrics ? "yes (atom_style superquadric)" : "NO");
    std::string models;
    for (const auto& model : info.normal_models) models += (models.empty() ? "" : " ") + model;
    fmt::print("normal models: {}\n", models.empty() ? "(none listed)" : models);
    const bool ours = std::find(info.normal_models.begin(), info.normal_models.end(), "two_stage/hysteresis") !=
                      info.normal_models.end();
    fmt::print("our model:     {}\n", ours ? "yes (two_stage/hysteresis)" : "NO (not Debian's stock binary?)");
    return info.has_superquadrics && ours ? 0 : 1;
  };
}

}  // namespace designer::cli
