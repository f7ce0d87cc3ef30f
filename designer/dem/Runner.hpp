#pragma once
// Runs one LIGGGHTS case in its own folder and says how it ended. A case is staged in a
// hidden partial folder and renamed into place only when it finished, so a crashed, killed
// or interrupted run never looks finished; a finished folder is re-used instead of re-run
// (its name is the hash of its inputs). Failed runs are kept as <name>.failed for the log.
// A case that writes checkpoints (Checkpoints.hpp) is asked for one every few minutes, and a
// later run of it goes on from the newest good one of a folder whose owner is gone.

#include <chrono>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "designer/dem/Case.hpp"

namespace designer::dem {

enum class RunStatus { finished, engine_missing, engine_error, lost_atoms, timeout, interrupted, crashed };

[[nodiscard]] std::string_view status_name(RunStatus status);

struct RunOptions {
  std::filesystem::path engine;  ///< our LIGGGHTS (dem::default_engine_path())
  int ranks = 1;                 ///< > 1 runs through mpirun
  double timeout_s = 3600;       ///< wall-clock limit of the run
  /// Called about every second while the engine runs: seconds so far and the newest
  /// thermo line of its log (for progress displays; "" before the first).
  std::function<void(double elapsed_s, const std::string& last_line)> on_progress;
  /// Called about every second with the folder the engine runs in, to read its outputs
  /// while it runs and to write files the script reads back (a stop request).
  std::function<void(const std::filesystem::path& work_dir)> watch;
  /// Wall seconds between checkpoints of a case that supports them; 0: no checkpoints.
  double checkpoint_every_s = 0;
  /// On an interrupt (Ctrl-C, SIGTERM), wait this long for a last checkpoint at the next
  /// sample before the engine is stopped.
  double checkpoint_grace_s = 90;
  /// Called with the work folder after a checkpoint's state became its resume.in and before
  /// the engine goes on from it: to cut the case's own outputs back to the checkpoint.
  std::function<void(const std::filesystem::path& work_dir, const std::filesystem::path& checkpoint)> on_resume;
  /// Messages for the user (a resumed run, a checkpoint refused); may be empty.
  std::function<void(const std::string&)> say;
};

/// One stretch of engine time of a run; a resumed run has several.
struct Segment {
  int from_checkpoint = 0;  ///< the checkpoint it went on from (0: the start)
  double wall_s = 0;        ///< its engine wall time
  double lost_wall_s = 0;   ///< of that, the time after its last checkpoint that a kill threw away
  std::string ended;        ///< "finished", "killed", "interrupted", or the failure
};

struct RunResult {
  RunStatus status = RunStatus::crashed;
  std::string message;            ///< the engine's ERROR line, or what happened
  double wall_s = 0;              ///< engine wall time of all segments
  bool reused = false;            ///< a finished folder was found and not re-run
  std::vector<Segment> segments;  ///< with checkpoints: each stretch of engine time
  std::filesystem::path folder;   ///< where the case and its outputs are

  [[nodiscard]] bool ok() const { return status == RunStatus::finished; }
};

/// Runs `writer`'s case in `folder` (re-using it if it finished before).
RunResult run_case(const CaseWriter& writer, const std::filesystem::path& folder, const RunOptions& options);

/// The ERROR message of a LIGGGHTS log or screen text ("" if none).
[[nodiscard]] std::string engine_error(const std::string& log_text);

}  // namespace designer::dem
