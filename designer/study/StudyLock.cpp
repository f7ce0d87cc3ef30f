#include "designer/study/StudyLock.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "designer/core/Error.hpp"

namespace designer::study {
namespace {

std::string read_holder(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  std::string line = text.str();
  while (!line.empty() && line.back() == '\n') line.pop_back();
  return line.empty() ? "another process" : line;
}

}  // namespace

StudyLock::StudyLock(const std::filesystem::path& out) {
  std::filesystem::create_directories(out);
  const auto file = out / ".lock";
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot open " + file.string());
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const std::string who = read_holder(file);
    ::close(fd_);
    fd_ = -1;
    throw core::InputError("--out", fmt::format("= {}: the study is being written by {}; wait for it to finish, "
                                                "or write elsewhere with --out",
                                                out.string(), who));
  }
  std::ifstream cmdline("/proc/self/cmdline");
  std::string command, word;
  while (std::getline(cmdline, word, '\0')) {
    if (!command.empty()) command += ' ';
    command += word;
  }
  const std::string text = fmt::format("pid {}: {}\n", ::getpid(), command);
  if (::ftruncate(fd_, 0) == 0) (void)!::write(fd_, text.data(), text.size());
}

StudyLock::~StudyLock() {
  if (fd_ >= 0) ::close(fd_);  // closing releases the lock
}

std::optional<std::string> StudyLock::holder(const std::filesystem::path& out) {
  const auto file = out / ".lock";
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  std::optional<std::string> who;
  if (::flock(fd, LOCK_SH | LOCK_NB) != 0) who = read_holder(file);
  ::close(fd);
  return who;
}

}  // namespace designer::study
