#include "designer/dem/Engine.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>

namespace designer::dem {
namespace fs = std::filesystem;

std::string engine_source_hash() {
  return DESIGNER_ENGINE_SOURCE_HASH;
}

fs::path default_engine_path() {
  if (const char* override_path = std::getenv("DESIGNER_LIGGGHTS")) return override_path;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return (ec ? fs::path(".") : self.parent_path()) / "liggghts-designer";
}

EngineInfo parse_engine_help(const std::string& help) {
  EngineInfo info;
  std::istringstream lines(help);
  std::string line, section;
  while (std::getline(lines, line)) {
    if (info.version.empty() && line.find("LIGGGHTS") != std::string::npos &&
        line.find("version") == std::string::npos && line.find("(") != std::string::npos) {
      info.version = line.substr(line.find("LIGGGHTS"));
      while (!info.version.empty() && (info.version.back() == ' ' || info.version.back() == '\r')) {
        info.version.pop_back();
      }
    }
    // Sections look like "* Atom styles:", then a blank line, then the names.
    if (line.starts_with("* ")) {
      section = line;
      continue;
    }
    std::istringstream words(line);
    std::string word;
    while (words >> word) {
      if (section.find("Atom styles") != std::string::npos && word == "superquadric") info.has_superquadrics = true;
      if (section.find("Normal models") != std::string::npos) {
        info.normal_models.push_back(word);
      }
    }
  }
  return info;
}

EngineInfo probe_engine(const fs::path& path) {
  EngineInfo info;
  if (!fs::exists(path) || ::access(path.c_str(), X_OK) != 0) {
    info.path = path;
    info.problem =
        fmt::format("{} not found or not executable (build it: cmake --build --preset release)", path.string());
    return info;
  }
  // -h prints the version and every compiled style and exits.
  // -log none: no log.liggghts in the caller's folder.
  const std::string command = fmt::format("'{}' -log none -h 2>&1", path.string());
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(::popen(command.c_str(), "r"), ::pclose);
  std::string help;
  if (pipe) {
    std::array<char, 4096> chunk{};
    size_t n;
    while ((n = std::fread(chunk.data(), 1, chunk.size(), pipe.get())) > 0) help.append(chunk.data(), n);
  }
  info = parse_engine_help(help);
  info.path = path;
  info.found = !info.version.empty();
  if (!info.found) info.problem = fmt::format("{} -h did not report a LIGGGHTS version", path.string());
  return info;
}

}  // namespace designer::dem
