// designer materials: the material library with its key values and where they came from.

#include <fmt/format.h>

#include "Commands.hpp"
#include "designer/materials/Material.hpp"

namespace designer::cli {

Runner add_materials_command(CLI::App& app) {
  auto* command = app.add_subcommand("materials", "list the material library (materials/*.toml) with key values");
  auto folder = std::make_shared<std::string>();
  auto verbose = std::make_shared<bool>(false);
  command->add_option("--library", *folder, "folder of material files (default: $DESIGNER_MATERIALS or materials/)");
  command->add_flag("--provenance", *verbose, "also print where every value came from");
  return [folder, verbose] {
    const auto library = folder->empty() ? materials::default_library() : std::filesystem::path(*folder);
    const auto all = materials::load_library(library);
    fmt::print("materials in {}:\n", library.string());
    fmt::print("  {:<15} {:>7} {:>16} {:>6} {:>8} {:>7} {:>11} {:>7} {:>8} {:>7}  {}\n", "name", "rho", "shape a/b/c",
               "n1/n2", "d_sph", "rho_sph", "k11", "k12/k11", "F12", "e p/w", "k11, F12 from");
    fmt::print("  {:<15} {:>7} {:>16} {:>6} {:>8} {:>7} {:>11} {:>7} {:>8} {:>7}\n", "", "kg/m3", "mm", "", "mm",
               "kg/m3", "N/m", "", "N", "");
    for (const auto& m : all) {
      const auto& s = m.shape;
      const std::string source = m.provenance.at("contact.particle.k11_n_per_m");
      fmt::print("  {:<15} {:>7.0f} {:>16} {:>6} {:>8.3f} {:>7.0f} {:>11.4g} {:>7.2f} {:>8.4g} {:>7}  {}\n", m.name,
                 m.solid.density,
                 fmt::format("{:.2f}/{:.2f}/{:.2f}", s.semi_axes[0] * 1e3, s.semi_axes[1] * 1e3, s.semi_axes[2] * 1e3),
                 fmt::format("{:g}/{:g}", s.blockiness[0], s.blockiness[1]), s.sphere_diameter * 1e3, s.sphere_density,
                 m.particle.k11, m.particle.ratio, m.particle.f12,
                 fmt::format("{:g}/{:g}", m.particle.restitution, m.wall.restitution),
                 source.substr(0, source.find(':')));
      if (*verbose) {
        for (const auto& [key, said] : m.provenance) fmt::print("      {:<32} {}\n", key, said);
      }
    }
    return 0;
  };
}

}  // namespace designer::cli
