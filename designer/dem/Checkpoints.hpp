#pragma once
// Checkpoints of a running case and the liveness of its work folder, so that a run of hours
// survives kill -9, a reboot or a cluster's time limit. A template that supports them
// includes checkpoint_request.in after each sample and, when designer asks for a new one,
// writes checkpoint.<n>/ (the engine's restart file, state.restart, and state.in, the
// resume.in that goes on from it) under a temporary name and renames it in one step. The
// runner touches heartbeat.json in the work folder every second; a folder whose owner is
// gone (a dead process of this host, or a heartbeat older than kStaleAfterS) may be adopted
// by the next run of the same case and resumed from its newest good checkpoint.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace designer::dem {

/// A complete checkpoint folder: checkpoint.<number>/ with state.restart and state.in.
struct Checkpoint {
  int number = 0;
  std::filesystem::path folder;
};

inline constexpr const char* kCheckpointRequest = "checkpoint_request.in";
inline constexpr const char* kResumeFile = "resume.in";
inline constexpr const char* kHeartbeat = "heartbeat.json";
/// Seconds without a heartbeat after which a work folder's owner counts as gone.
inline constexpr double kStaleAfterS = 120;

/// The complete checkpoints in a work folder, oldest first.
[[nodiscard]] std::vector<Checkpoint> list_checkpoints(const std::filesystem::path& work_dir);

/// Why `checkpoint` cannot continue the case named `case_name` (its folder name, the hash of
/// its inputs), or "" when it can: state.in must name that case and end with its last line,
/// and the restart file must not be empty.
[[nodiscard]] std::string checkpoint_problem(const Checkpoint& checkpoint, const std::string& case_name);

/// Removes all but the newest `keep` checkpoints, and a checkpoint.tmp left half-written.
void prune_checkpoints(const std::filesystem::path& work_dir, int keep);

/// checkpoint_request.in: ask the engine for checkpoint `number` of case `case_name`.
void request_checkpoint(const std::filesystem::path& work_dir, int number, const std::string& case_name);

/// What the owner of a work folder last said about itself.
struct Heartbeat {
  long pid = 0;
  std::string host;
  long engine_group = 0;         ///< the engine's process group (it may outlive a killed owner)
  double wall_s = 0;             ///< engine wall time of the owner's segment so far
  int checkpoint = 0;            ///< the newest checkpoint it had seen written (0: none)
  double checkpoint_wall_s = 0;  ///< its segment's wall time when that one appeared
  double age_s = 0;              ///< seconds since it was written (from the file's time)
  bool released = false;         ///< the owner stopped and left the folder for the next run
};

void write_heartbeat(const std::filesystem::path& work_dir, const Heartbeat& heartbeat);
[[nodiscard]] std::optional<Heartbeat> read_heartbeat(const std::filesystem::path& work_dir);

/// Ends what is left of a dead owner's engine on this host (its ranks may outlive designer by
/// a moment), so that nothing writes into a folder that a new run takes over.
void stop_leftover_engine(const Heartbeat& heartbeat);

/// True when nobody runs in `work_dir` any more: its owner, named by the heartbeat or else by
/// the folder's `.partial-<pid>@<host>` name, is a dead process of this host, or its
/// heartbeat is older than kStaleAfterS.
[[nodiscard]] bool owner_gone(const std::filesystem::path& work_dir);

/// The work folders of the case `destination` that a new run may go on from: staging folders
/// whose owner is gone and the `.failed` folder, each holding a checkpoint; newest first.
[[nodiscard]] std::vector<std::filesystem::path> resumable_folders(const std::filesystem::path& destination);

/// A staging folder of `destination` that still has a live owner (another process running the
/// same case), if any.
[[nodiscard]] std::optional<std::filesystem::path> busy_folder(const std::filesystem::path& destination);

}  // namespace designer::dem
