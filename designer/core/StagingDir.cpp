#include "designer/core/StagingDir.hpp"

#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>

namespace designer::core {

namespace fs = std::filesystem;

std::string host_name() {
  char name[256] = {};
  return ::gethostname(name, sizeof name - 1) == 0 ? std::string(name) : std::string("localhost");
}

fs::path staging_path(const fs::path& destination) {
  return destination.parent_path() /
         fmt::format(".{}.partial-{}@{}", destination.filename().string(), ::getpid(), host_name());
}

void remove_stale_staging(const fs::path& destination) {
  const std::string host = host_name();
  const std::string name = destination.filename().string();
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(destination.parent_path(), ec)) {
    const std::string entry_name = entry.path().filename().string();
    const std::string prefixes[] = {"." + name + ".partial-", "." + name + ".old-"};
    for (const auto& prefix : prefixes) {
      if (!entry_name.starts_with(prefix)) continue;
      char* end = nullptr;
      const long pid = std::strtol(entry_name.c_str() + prefix.size(), &end, 10);
      const std::string owner = *end == '@' ? std::string(end + 1) : host;
      if (pid <= 0 || owner != host || pid == ::getpid()) continue;
      if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
        std::error_code ignored;
        // A set-aside folder whose commit died between its two renames is the only copy of
        // the previous result: it goes back. Everything else is debris.
        if (prefix.ends_with(".old-") && !fs::exists(destination)) {
          fs::rename(entry.path(), destination, ignored);
        } else {
          fs::remove_all(entry.path(), ignored);
        }
      }
    }
  }
}

StagingDir::StagingDir(fs::path destination) : destination_(fs::absolute(std::move(destination))) {
  destination_ = destination_.lexically_normal();
  if (destination_.filename().empty()) destination_ = destination_.parent_path();
  fs::create_directories(destination_.parent_path());
  remove_stale_staging(destination_);
  staging_ = staging_path(destination_);
  fs::remove_all(staging_);
  fs::create_directories(staging_);
}

StagingDir::~StagingDir() {
  if (committed_) return;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
}

void StagingDir::commit() {
  const fs::path old = destination_.parent_path() /
                       fmt::format(".{}.old-{}@{}", destination_.filename().string(), ::getpid(), host_name());
  const bool had_old = fs::exists(destination_);
  if (had_old) fs::rename(destination_, old);
  fs::rename(staging_, destination_);
  committed_ = true;
  if (had_old) fs::remove_all(old);
}

}  // namespace designer::core
