#pragma once
// Results are built in a staging folder beside their destination and renamed into place at
// the end, so that a failed or killed command leaves no half-written results behind.

#include <filesystem>
#include <string>

namespace designer::core {

class StagingDir {
 public:
  /// Creates `<parent>/.<name>.partial-<pid>` for the final folder `destination`.
  explicit StagingDir(std::filesystem::path destination);
  ~StagingDir();  ///< removes the staging folder unless commit() succeeded
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;

  [[nodiscard]] const std::filesystem::path& path() const noexcept { return staging_; }

  /// Replaces `destination` by the staged folder. The old folder, if any, is moved aside
  /// first and removed only after the rename succeeded.
  void commit();

 private:
  std::filesystem::path destination_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

/// This machine's name (for staging folders and run heartbeats).
[[nodiscard]] std::string host_name();

/// This process's staging folder for `destination`: `<parent>/.<name>.partial-<pid>@<host>`.
[[nodiscard]] std::filesystem::path staging_path(const std::filesystem::path& destination);

/// Removes the staging and set-aside folders of `destination` that processes of this host
/// left when they died (kill -9, a crash): they were never results. The host in the name
/// keeps a live process of another node on a shared file system from being taken for dead.
void remove_stale_staging(const std::filesystem::path& destination);

}  // namespace designer::core
