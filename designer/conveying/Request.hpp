#pragma once
// What one conveying evaluation is (a design, a material, a shape, the settings, a screw speed
// and a seed) and where evaluations run.

#include <filesystem>
#include <functional>
#include <string>

#include "designer/conveying/Settings.hpp"
#include "designer/dem/Runner.hpp"
#include "designer/materials/Material.hpp"
#include "designer/params/FeedZoneSpec.hpp"

namespace designer::conveying {

struct Request {
  params::FeedZoneSpec design;
  materials::Material material;
  materials::Shape shape = materials::Shape::sphere;
  Settings settings;
  double rpm = 100;
  int seed = 1;
};

/// The run a continued request starts from: the same request at the donor's stiffness, from
/// scratch.
[[nodiscard]] Request donor_request(const Request& request);

/// Where and how evaluations run.
struct Context {
  std::filesystem::path out;                    ///< results/<study>: geometry/ and runs/ live here
  dem::RunOptions run;                          ///< engine, ranks, timeout
  std::string command_line;                     ///< for provenance.json
  std::function<void(const std::string&)> say;  ///< progress lines for the user
};

}  // namespace designer::conveying
