#pragma once
// Where a study's evaluations execute. A job is one `designer simulate` command line with its
// log; a backend starts jobs within its capacity and says when they end. The results
// themselves are files the job writes into the results tree, so a backend carries only the
// exit code. Two backends: this machine (a pool within the core budget) and SLURM.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace designer::jobs {

struct Job {
  std::string id;                 ///< unique and stable (the evaluation's key)
  std::string name;               ///< short label for people and the scheduler
  std::vector<std::string> argv;  ///< argv[0] is an absolute path
  std::filesystem::path log;      ///< stdout and stderr of the job
  int cores = 1;                  ///< cores the job keeps busy (its MPI ranks)
  double time_limit_s = 3600;     ///< the scheduler's limit (SLURM --time)
};

struct Finished {
  std::string id;
  int exit_code = -1;   ///< the command's exit code; -1: unknown (killed, cancelled)
  std::string message;  ///< what the backend knows beyond the code, e.g. the SLURM state
};

class Backend {
 public:
  virtual ~Backend() = default;
  [[nodiscard]] virtual std::string name() const = 0;
  /// Whether `job` can start now without oversubscribing (local) or flooding (SLURM).
  [[nodiscard]] virtual bool can_start(const Job& job) const = 0;
  /// Starts the job, or re-attaches to it when an earlier process of this study left it
  /// running (SLURM: the job is still queued or running, or has already finished).
  virtual void start(const Job& job) = 0;
  /// The jobs that ended since the last call.
  [[nodiscard]] virtual std::vector<Finished> poll() = 0;
  [[nodiscard]] virtual size_t running() const = 0;
  /// On Ctrl-C: local jobs are stopped (each discards its unfinished run); SLURM jobs keep
  /// running on the cluster and the next run of the study collects them. Returns a note.
  virtual std::string stop_all() = 0;
};

/// This machine: at most `jobs` at once and at most `cores` cores busy.
[[nodiscard]] std::unique_ptr<Backend> local_backend(int jobs, int cores);

struct SlurmOptions {
  std::filesystem::path state_dir;  ///< <results>/slurm/: job scripts, ids, exit codes
  int max_jobs = 64;                ///< jobs in the queue at once
  std::string partition;            ///< empty: the cluster's default
  std::vector<std::string> extra;   ///< more sbatch options, e.g. --account=x
};

/// SLURM through sbatch / squeue / scancel: one batch job per evaluation. Job ids and exit
/// codes are files in `state_dir`, so that a restarted sweep re-attaches to its jobs.
[[nodiscard]] std::unique_ptr<Backend> slurm_backend(SlurmOptions options);

/// Cores of this machine that this process may use (sched_getaffinity).
[[nodiscard]] int available_cores();

}  // namespace designer::jobs
