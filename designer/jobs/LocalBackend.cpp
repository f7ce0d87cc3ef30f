// The local pool: each job is a child process in its own process group (so that a job's
// mpirun and ranks stop together), tied to this process by PDEATHSIG so that a killed
// sweep leaves no orphan simulations behind.

#include <fcntl.h>
#include <fmt/format.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <stdexcept>
#include <thread>

#include "designer/jobs/Jobs.hpp"

namespace designer::jobs {
namespace {

class LocalBackend final : public Backend {
 public:
  LocalBackend(int jobs, int cores) : max_jobs_(jobs), cores_(cores) {}
  ~LocalBackend() override { (void)stop_all(); }

  std::string name() const override { return fmt::format("local ({} at once, {} cores)", max_jobs_, cores_); }

  bool can_start(const Job& job) const override {
    return static_cast<int>(children_.size()) < max_jobs_ && busy_ + job.cores <= cores_;
  }

  void start(const Job& job) override {
    std::filesystem::create_directories(job.log.parent_path());
    // Everything the child needs is prepared here: after fork it only makes system calls.
    std::vector<char*> argv;
    for (const auto& word : job.argv) argv.push_back(const_cast<char*>(word.c_str()));
    argv.push_back(nullptr);
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid < 0) throw std::runtime_error("fork failed: cannot start " + job.name);
    if (pid == 0) {
      ::setpgid(0, 0);
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) _exit(125);  // the sweep died before prctl took effect
      const int log = ::open(job.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (log < 0) _exit(126);
      ::dup2(log, 1);
      ::dup2(log, 2);
      const int null = ::open("/dev/null", O_RDONLY);
      if (null >= 0) ::dup2(null, 0);
      ::execv(argv[0], argv.data());
      _exit(127);
    }
    ::setpgid(pid, pid);
    children_[pid] = {job.id, job.cores};
    busy_ += job.cores;
  }

  std::vector<Finished> poll() override {
    std::vector<Finished> done;
    for (auto it = children_.begin(); it != children_.end();) {
      int status = 0;
      if (::waitpid(it->first, &status, WNOHANG) != it->first) {
        ++it;
        continue;
      }
      Finished f{it->second.id, -1, {}};
      if (WIFEXITED(status)) {
        f.exit_code = WEXITSTATUS(status);
      } else if (WIFSIGNALED(status)) {
        f.message = fmt::format("killed by signal {}", WTERMSIG(status));
      }
      busy_ -= it->second.cores;
      done.push_back(std::move(f));
      it = children_.erase(it);
    }
    return done;
  }

  size_t running() const override { return children_.size(); }

  std::string stop_all() override {
    if (children_.empty()) return {};
    const size_t count = children_.size();
    // SIGINT: designer simulate stops its engine and discards the unfinished run.
    for (const auto& [pid, child] : children_) ::kill(-pid, SIGINT);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!children_.empty() && std::chrono::steady_clock::now() < deadline) {
      (void)poll();
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    for (const auto& [pid, child] : children_) {
      ::kill(-pid, SIGKILL);
      int status = 0;
      ::waitpid(pid, &status, 0);
    }
    children_.clear();
    busy_ = 0;
    return fmt::format("{} running evaluation{} stopped", count, count == 1 ? "" : "s");
  }

 private:
  struct Child {
    std::string id;
    int cores = 1;
  };
  int max_jobs_, cores_;
  int busy_ = 0;
  std::map<pid_t, Child> children_;
};

}  // namespace

std::unique_ptr<Backend> local_backend(int jobs, int cores) {
  return std::make_unique<LocalBackend>(jobs, cores);
}

int available_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (::sched_getaffinity(0, sizeof(set), &set) == 0) return CPU_COUNT(&set);
  const long n = ::sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? static_cast<int>(n) : 1;
}

}  // namespace designer::jobs
