#include "designer/core/Workers.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>

#include "designer/core/Error.hpp"

namespace designer::core {
namespace {

using Clock = std::chrono::steady_clock;

// Status pipe protocol, one line per message:
//   "B <limit_s> <operation>"  an operation begins
//   "E"                        it ended
//   "X <message>"              the worker failed with this message
void write_line(int fd, std::string line) {
  if (fd < 0) return;
  std::replace(line.begin(), line.end(), '\n', ' ');
  line += '\n';
  const char* data = line.data();
  size_t left = line.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    data += n;
    left -= static_cast<size_t>(n);
  }
}

struct Child {
  std::string name;
  pid_t pid = -1;
  int fd = -1;
  std::string buffer;
  std::optional<std::string> operation;  // the operation it is in, if any
  Clock::time_point operation_deadline;
  Clock::time_point operation_started;
  double operation_limit_s = 0;
  std::string failure;
  bool exited = false;
  int status = 0;
  rusage usage{};
  Clock::time_point started;
  double wall_s = 0;
};

// DESIGNER_TRACE=1 prints each operation's duration to stderr (for profiling).
const bool kTrace = std::getenv("DESIGNER_TRACE") != nullptr;

void handle_line(Child& child, const std::string& line) {
  if (line.starts_with("B ")) {
    child.operation_started = Clock::now();
    const auto space = line.find(' ', 2);
    child.operation_limit_s = std::stod(line.substr(2, space - 2));
    child.operation = line.substr(space + 1);
    child.operation_deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                  std::chrono::duration<double>(child.operation_limit_s));
  } else if (line == "E") {
    if (kTrace && child.operation) {
      std::fprintf(stderr, "[trace] %s: %s %.3f s (at %.3f s)\n", child.name.c_str(), child.operation->c_str(),
                   std::chrono::duration<double>(Clock::now() - child.operation_started).count(),
                   std::chrono::duration<double>(Clock::now() - child.started).count());
    }
    child.operation.reset();
  } else if (line.starts_with("X ")) {
    child.failure = line.substr(2);
  }
}

void drain(Child& child) {
  char chunk[4096];
  for (;;) {
    const ssize_t n = ::read(child.fd, chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      child.wall_s = std::chrono::duration<double>(Clock::now() - child.started).count();
      ::close(child.fd);
      child.fd = -1;
      return;
    }
    child.buffer.append(chunk, static_cast<size_t>(n));
    size_t newline;
    while ((newline = child.buffer.find('\n')) != std::string::npos) {
      handle_line(child, child.buffer.substr(0, newline));
      child.buffer.erase(0, newline + 1);
    }
    if (n < static_cast<ssize_t>(sizeof chunk)) return;
  }
}

void kill_all(std::vector<Child>& children) {
  for (auto& child : children) {
    if (child.exited) continue;
    ::kill(child.pid, SIGKILL);
    ::wait4(child.pid, &child.status, 0, &child.usage);
    child.exited = true;
  }
}

[[noreturn]] void run_child(const WorkerTask& task, int fd) {
  // CAD kernels print progress to stdout; a worker's output is its files and the pipe.
  if (const int null = ::open("/dev/null", O_WRONLY); null >= 0) {
    ::dup2(null, STDOUT_FILENO);
    ::close(null);
  }
  try {
    task.body(OperationLog(fd));
  } catch (const std::exception& error) {
    write_line(fd, "X " + std::string(error.what()));
    ::_exit(1);
  } catch (const std::string& error) {  // gmsh throws plain strings
    write_line(fd, "X " + error);
    ::_exit(1);
  } catch (...) {
    write_line(fd, "X unknown exception");
    ::_exit(1);
  }
  ::_exit(0);  // no atexit handlers or static destructors of the parent's copy
}

}  // namespace

void OperationLog::begin(std::string_view operation, double limit_s) const {
  write_line(fd_, fmt::format("B {} {}", limit_s, operation));
}

void OperationLog::end() const {
  write_line(fd_, "E");
}

std::vector<WorkerResult> run_workers(std::vector<WorkerTask> tasks, std::chrono::duration<double> total_limit) {
  std::vector<Child> children;
  children.reserve(tasks.size());
  const auto start = Clock::now();
  const auto total_deadline = start + std::chrono::duration_cast<Clock::duration>(total_limit);

  for (const auto& task : tasks) {
    int fds[2];
    if (::pipe(fds) != 0) {
      kill_all(children);
      throw DesignError(fmt::format("cannot create a pipe: {}", std::strerror(errno)));
    }
    std::fflush(nullptr);  // the child must not flush the parent's buffered output again
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid < 0) {
      kill_all(children);
      throw DesignError(fmt::format("cannot start worker {}: {}", task.name, std::strerror(errno)));
    }
    if (pid == 0) {
      // A worker dies with designer: an orphan would hold designer's inherited descriptors
      // (the study lock among them) and a core for a result nobody reads.
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(1);
      ::close(fds[0]);
      for (const auto& other : children) ::close(other.fd);
      run_child(task, fds[1]);
    }
    ::close(fds[1]);
    Child child;
    child.name = task.name;
    child.pid = pid;
    child.fd = fds[0];
    child.started = Clock::now();
    children.push_back(std::move(child));
  }

  for (;;) {
    std::vector<pollfd> polls;
    std::vector<Child*> polled;
    auto next_deadline = total_deadline;
    for (auto& child : children) {
      if (child.fd < 0) continue;
      polls.push_back(pollfd{child.fd, POLLIN, 0});
      polled.push_back(&child);
      if (child.operation) next_deadline = std::min(next_deadline, child.operation_deadline);
    }
    if (polls.empty()) break;
    const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(next_deadline - Clock::now());
    const int ready = ::poll(polls.data(), polls.size(), static_cast<int>(std::max<long>(0, wait.count()) + 1));
    if (ready < 0 && errno != EINTR) {
      kill_all(children);
      throw DesignError(fmt::format("waiting for workers failed: {}", std::strerror(errno)));
    }
    for (size_t i = 0; i < polls.size(); ++i) {
      if (polls[i].revents != 0) drain(*polled[i]);
    }
    const auto now = Clock::now();
    for (auto& child : children) {
      if (child.fd >= 0 && child.operation && now > child.operation_deadline) {
        const std::string what = fmt::format("{}: operation '{}' did not finish within its time limit of {} s (killed)",
                                             child.name, *child.operation, child.operation_limit_s);
        kill_all(children);
        throw DesignError(what);
      }
    }
    if (now > total_deadline) {
      kill_all(children);
      throw DesignError(fmt::format("workers did not finish within {} s (killed)", total_limit.count()));
    }
  }

  std::vector<WorkerResult> results;
  std::string failures;
  for (auto& child : children) {
    if (!child.exited) {
      ::wait4(child.pid, &child.status, 0, &child.usage);
      child.exited = true;
    }
    std::string failure = child.failure;
    if (failure.empty() && WIFSIGNALED(child.status)) {
      failure = fmt::format("crashed with signal {} ({}){}", WTERMSIG(child.status), strsignal(WTERMSIG(child.status)),
                            child.operation ? " in operation '" + *child.operation + "'" : "");
    } else if (failure.empty() && WEXITSTATUS(child.status) != 0) {
      failure = fmt::format("exited with code {}", WEXITSTATUS(child.status));
    }
    if (!failure.empty()) {
      if (!failures.empty()) failures += "; ";
      failures += child.name + ": " + failure;
      continue;
    }
    const auto seconds = [](const timeval& t) { return double(t.tv_sec) + 1e-6 * double(t.tv_usec); };
    results.push_back(WorkerResult{child.name, child.wall_s,
                                   seconds(child.usage.ru_utime) + seconds(child.usage.ru_stime),
                                   child.usage.ru_maxrss});
  }
  if (!failures.empty()) throw DesignError(failures);
  return results;
}

}  // namespace designer::core
