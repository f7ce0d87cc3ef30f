#pragma once
// Results are built in a staging folder beside their destination and renamed into place at
// the end, so that a failed or killed command leaves no half-written results behind.

#include <filesystem>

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

}  // namespace designer::core
