#pragma once
// One writer per results folder: a sweep holds an flock on <out>/.lock while it runs, so a
// second sweep (or optimize) of the same study fails at once instead of racing it. The
// kernel drops the lock when the process dies, kill -9 included, so no stale lock remains.

#include <filesystem>
#include <optional>
#include <string>

namespace designer::study {

class StudyLock {
 public:
  /// Takes the lock or throws core::InputError naming `--out`, the folder and the holder.
  explicit StudyLock(const std::filesystem::path& out);
  ~StudyLock();
  StudyLock(const StudyLock&) = delete;
  StudyLock& operator=(const StudyLock&) = delete;

  /// Who holds the lock of `out` now ("pid 123: designer sweep ..."), if anyone.
  [[nodiscard]] static std::optional<std::string> holder(const std::filesystem::path& out);

 private:
  int fd_ = -1;
};

}  // namespace designer::study
