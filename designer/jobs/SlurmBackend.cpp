// SLURM: one batch job per evaluation. The batch script runs the evaluation's command and
// then writes its exit code to <id>.exit; the job id is kept in <id>.jobid. Both are plain
// files in the results tree, so a sweep that is restarted (or runs on another login node)
// finds its jobs again: a job still queued or running is adopted, not submitted twice.

#include <fmt/format.h>
#include <pwd.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include "designer/core/Text.hpp"
#include "designer/jobs/Jobs.hpp"

namespace designer::jobs {
namespace {

/// Seconds before a job's time limit at which SLURM asks it to checkpoint and requeue: a
/// sample and a restart file fit, with room.
constexpr int kRequeueLeadS = 300;

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct CommandOutput {
  int code = -1;
  std::string text;
};

// Runs a scheduler command and returns its standard output (stderr joins it for messages).
// In a session of its own (setsid --wait), so that the terminal's Ctrl-C reaches the sweep,
// which then decides, and not a half-done sbatch.
CommandOutput run(const std::string& command) {
  CommandOutput out;
  FILE* pipe = ::popen(("setsid --wait " + command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return out;
  char buffer[4096];
  size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) out.text.append(buffer, n);
  const int status = ::pclose(pipe);
  out.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

std::string trim(std::string text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front()))) text.erase(0, 1);
  return text;
}

std::string user_name() {
  const passwd* entry = ::getpwuid(::getuid());
  return entry != nullptr ? entry->pw_name : "root";
}

class SlurmBackend final : public Backend {
 public:
  explicit SlurmBackend(SlurmOptions options) : options_(std::move(options)) {
    if (run("sbatch --version").code != 0 || run("squeue -h -o %i -u " + core::shell_quote(user_name())).code != 0) {
      throw std::runtime_error(
          "--backend slurm: sbatch not found or not working (is SLURM installed and SLURM_CONF set?)");
    }
  }

  std::string name() const override { return "slurm"; }

  bool can_start(const Job&) const override { return static_cast<int>(jobs_.size()) < options_.max_jobs; }

  void start(const Job& job) override {
    fs::create_directories(options_.state_dir);
    const fs::path id_file = file(job.id, "jobid");
    if (fs::exists(id_file)) {
      // Left by an earlier process of this study: adopt it while SLURM still has it.
      if (!adoptable_) adoptable_ = active();
      const std::string old = trim(core::read_file_or_empty(id_file));
      if (!old.empty() && adoptable_->count(old) != 0) {
        jobs_[job.id] = {old};
        return;
      }
    }
    fs::remove(file(job.id, "exit"));
    fs::create_directories(job.log.parent_path());
    std::string script = "#!/bin/bash\n";
    script += fmt::format("#SBATCH --job-name={}\n", job.name);
    script += fmt::format("#SBATCH --output={}\n", job.log.string());
    script += fmt::format("#SBATCH --ntasks={}\n", job.cores);
    const double minutes = std::clamp(std::ceil(job.time_limit_s / 60), 1.0, 60.0 * 24 * 365);
    script += fmt::format("#SBATCH --time={}\n", static_cast<long>(minutes));
    if (!options_.partition.empty()) script += fmt::format("#SBATCH --partition={}\n", options_.partition);
    for (const auto& option : options_.extra) script += fmt::format("#SBATCH {}\n", option);
    // Near its time limit SLURM signals this shell (USR1, kRequeueLeadS ahead): the command
    // writes a last checkpoint and stops, and the job goes back into the queue, where its
    // next start goes on from that checkpoint. The log is appended to across starts.
    script += "#SBATCH --requeue\n#SBATCH --open-mode=append\n";
    script += fmt::format("#SBATCH --signal=B:USR1@{}\n", kRequeueLeadS);
    script += fmt::format("cd {}\n", core::shell_quote(fs::current_path().string()));
    std::string command;
    for (const auto& word : job.argv) {
      if (!command.empty()) command += ' ';
      command += core::shell_quote(word);
    }
    script +=
        "requeue() { kill -TERM \"$child\" 2>/dev/null; wait \"$child\"; scontrol requeue \"$SLURM_JOB_ID\"; exit 0; "
        "}\n"
        "trap requeue USR1\n";
    script += command + " &\nchild=$!\nwait \"$child\"\n";
    const std::string exit_file = file(job.id, "exit").string();
    script += fmt::format("code=$?\necho $code > {0}.partial && mv {0}.partial {0}\nexit $code\n",
                          core::shell_quote(exit_file));
    const fs::path script_file = file(job.id, "sh");
    core::write_file_atomic(script_file, script);

    const auto submitted = run("sbatch --parsable " + core::shell_quote(script_file.string()));
    const std::string id = trim(submitted.text.substr(0, submitted.text.find(';')));
    if (submitted.code != 0 || id.empty() || id.find_first_not_of("0123456789_") != std::string::npos) {
      throw std::runtime_error(fmt::format("sbatch failed for {}: {}", job.name, trim(submitted.text)));
    }
    core::write_file_atomic(id_file, id + "\n");
    jobs_[job.id] = {id};
  }

  std::vector<Finished> poll() override {
    std::vector<Finished> done;
    // The queue is asked at most every few seconds: a real cluster's controller is shared.
    // A failed query (a busy controller) only means "no news this round".
    std::optional<std::set<std::string>> queued;
    if (Clock::now() - last_query_ > std::chrono::seconds(3)) {
      last_query_ = Clock::now();
      try {
        queued = active();
      } catch (const std::runtime_error&) {
        queued.reset();
      }
    }
    for (auto it = jobs_.begin(); it != jobs_.end();) {
      Tracked& job = it->second;
      const fs::path exit_file = file(it->first, "exit");
      if (fs::exists(exit_file)) {
        const std::string code = trim(core::read_file_or_empty(exit_file));
        done.push_back({it->first, code.empty() ? -1 : std::atoi(code.c_str()), {}});
        it = jobs_.erase(it);
        continue;
      }
      if (queued) {
        if (queued->count(job.slurm_id) != 0) {
          job.gone_since.reset();
        } else if (!job.gone_since) {
          job.gone_since = Clock::now();
        } else {
          // Gone from the queue without an exit record. Cancelled, or never started: say so
          // now. Otherwise the record may still be on its way (a shared file system's cache),
          // so wait a minute before calling it lost.
          const std::string state = job_state(job.slurm_id);
          const bool never_writes = state == "CANCELLED" || state == "TIMEOUT" || state == "NODE_FAIL" ||
                                    state == "BOOT_FAIL" || state == "DEADLINE" || state == "OUT_OF_MEMORY" ||
                                    state == "PREEMPTED";
          if (never_writes || Clock::now() - *job.gone_since > std::chrono::seconds(60)) {
            done.push_back({it->first, -1,
                            fmt::format("SLURM job {} ended without an exit record (state {})", job.slurm_id, state)});
            it = jobs_.erase(it);
            continue;
          }
        }
      }
      ++it;
    }
    return done;
  }

  size_t running() const override { return jobs_.size(); }

  std::string stop_all() override {
    if (jobs_.empty()) return {};
    std::string ids;
    for (const auto& [id, job] : jobs_) {
      if (!ids.empty()) ids += ',';
      ids += job.slurm_id;
    }
    return fmt::format(
        "{} SLURM job{} keep running ({}): run the same command again to collect them, or cancel them with scancel",
        jobs_.size(), jobs_.size() == 1 ? "" : "s", ids);
  }

 private:
  struct Tracked {
    std::string slurm_id;
    std::optional<Clock::time_point> gone_since = {};  ///< first poll that did not list it
  };

  // SLURM's word for a job that left the queue ("unknown" once its record is purged).
  static std::string job_state(const std::string& slurm_id) {
    const auto show = run("scontrol show job -o " + slurm_id);
    const auto at = show.text.find("JobState=");
    if (show.code != 0 || at == std::string::npos) return "unknown";
    return show.text.substr(at + 9, show.text.find(' ', at) - at - 9);
  }

  fs::path file(const std::string& id, const char* extension) const {
    return options_.state_dir / fmt::format("{}.{}", id, extension);
  }

  // Ids of this user's jobs that are pending or running.
  std::set<std::string> active() const {
    // -a: jobs in hidden partitions too; by user, so one call covers all of them.
    const auto out = run(fmt::format("squeue -a -h -o '%i %T' -u {}", core::shell_quote(user_name())));
    if (out.code != 0) throw std::runtime_error("squeue failed: " + trim(out.text));
    std::set<std::string> ids;
    std::istringstream lines(out.text);
    std::string id, state;
    while (lines >> id >> state) {
      if (state != "COMPLETED" && state != "CANCELLED" && state != "FAILED" && state != "TIMEOUT" &&
          state != "NODE_FAIL" && state != "OUT_OF_MEMORY" && state != "PREEMPTED" && state != "BOOT_FAIL" &&
          state != "DEADLINE") {
        ids.insert(id);
      }
    }
    return ids;
  }

  SlurmOptions options_;
  std::map<std::string, Tracked> jobs_;
  std::optional<std::set<std::string>> adoptable_;  ///< the queue when this process started
  Clock::time_point last_query_ = Clock::now() - std::chrono::hours(1);
};

}  // namespace

std::unique_ptr<Backend> slurm_backend(SlurmOptions options) {
  return std::make_unique<SlurmBackend>(std::move(options));
}

}  // namespace designer::jobs
