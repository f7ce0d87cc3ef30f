// designer params: every geometry parameter with its unit, default and meaning.

#include <fmt/format.h>

#include "Commands.hpp"
#include "designer/params/Parameters.hpp"

namespace designer::cli {

Runner add_params_command(CLI::App& app) {
  app.add_subcommand("params", "list the geometry parameters of a study file with their defaults and sources");
  return [] {
    const params::FeedZoneSpec defaults;
    fmt::print(
        "Geometry parameters (study-file key = default). [paper] = Thieleke & Bonten 2021, "
        "doi:10.3390/polym13101540; [choice] = our documented default.\n\n");
    for (const auto& info : params::geometry_parameters()) {
      fmt::print("{} = {}\n    {}\n", info.key, params::format_value(info, info.get(defaults)), info.help);
    }
    return 0;
  };
}

}  // namespace designer::cli
