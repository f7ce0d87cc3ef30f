#pragma once
// Which LIGGGHTS executable designer runs, and what it can do. Our build
// (designer/engine/) installs build/<preset>/bin/liggghts-designer next to the designer
// executable; DESIGNER_LIGGGHTS overrides the path.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace designer::dem {

struct EngineInfo {
  std::filesystem::path path;
  bool found = false;
  std::string version;                     ///< "LIGGGHTS-PUBLIC 3.8.0, compiled 2026-12-14-..." as it reports itself
  bool has_superquadrics = false;          ///< atom style superquadric compiled in
  std::vector<std::string> normal_models;  ///< normal contact-model keywords it knows
  std::string problem;                     ///< why it is unusable, if it is
};

/// The engine designer will use: $DESIGNER_LIGGGHTS, else liggghts-designer beside the
/// running executable.
[[nodiscard]] std::filesystem::path default_engine_path();

/// A hash of the engine's sources as this designer was built with them (Debian's source
/// package, our patches and model files, the flags). Every case's fingerprint contains it, so
/// that a run made by another engine build is not taken for one of this build's. An engine
/// given by DESIGNER_LIGGGHTS is assumed to be built from the same sources.
[[nodiscard]] std::string engine_source_hash();

/// Runs `<engine> -h` and reads its version and styles from the help text.
[[nodiscard]] EngineInfo probe_engine(const std::filesystem::path& path);

/// The same reading, from help text already captured (tested without the engine).
[[nodiscard]] EngineInfo parse_engine_help(const std::string& help);

}  // namespace designer::dem
