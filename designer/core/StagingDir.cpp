#include "designer/core/StagingDir.hpp"

#include <fmt/format.h>
#include <unistd.h>

namespace designer::core {

namespace fs = std::filesystem;

StagingDir::StagingDir(fs::path destination) : destination_(fs::absolute(std::move(destination))) {
  destination_ = destination_.lexically_normal();
  if (destination_.filename().empty()) destination_ = destination_.parent_path();
  fs::create_directories(destination_.parent_path());
  staging_ = destination_.parent_path() / fmt::format(".{}.partial-{}", destination_.filename().string(), ::getpid());
  fs::remove_all(staging_);
  fs::create_directories(staging_);
}

StagingDir::~StagingDir() {
  if (committed_) return;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
}

void StagingDir::commit() {
  const fs::path old =
      destination_.parent_path() / fmt::format(".{}.old-{}", destination_.filename().string(), ::getpid());
  const bool had_old = fs::exists(destination_);
  if (had_old) fs::rename(destination_, old);
  fs::rename(staging_, destination_);
  committed_ = true;
  if (had_old) fs::remove_all(old);
}

}  // namespace designer::core
