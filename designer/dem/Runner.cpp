#include "designer/dem/Runner.hpp"

#include "designer/core/StagingDir.hpp"
#include "designer/dem/Checkpoints.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <cerrno>
#include <cstdlib>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <vector>

#include "designer/core/Interrupt.hpp"
#include "designer/core/Text.hpp"

namespace designer::dem {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr const char* kStatusFile = "STATUS.json";
constexpr const char* kLog = "log.liggghts";
constexpr const char* kScreen = "screen.txt";

// A thermo row: numbers only. ("1 by 1 by 2 MPI processor grid" starts with one too.)
bool is_thermo_row(const std::string& line) {
  std::istringstream words(line);
  std::string word;
  int count = 0;
  while (words >> word) {
    if (!core::parse_number(word)) return false;
    ++count;
  }
  return count > 0;
}

// The newest thermo row of a LIGGGHTS output.
std::string last_thermo_line(const fs::path& output) {
  std::ifstream in(output, std::ios::ate);
  if (!in) return {};
  const auto size = static_cast<long>(in.tellg());
  const long start = std::max(0L, size - 4096);
  in.seekg(start);
  std::string line, last;
  while (std::getline(in, line)) {
    if (is_thermo_row(line)) last = line;
  }
  return last;
}

RunResult read_status(const fs::path& folder) {
  RunResult result;
  result.folder = folder;
  const auto j = nlohmann::json::parse(core::read_file_or_empty(folder / kStatusFile), nullptr, false);
  if (j.is_discarded() || !j.contains("status")) return result;
  result.status = j.at("status") == "finished" ? RunStatus::finished : RunStatus::crashed;
  result.message = j.value("message", "");
  result.wall_s = j.value("wall_s", 0.0);
  return result;
}

void write_status(const fs::path& folder, const RunResult& result, const std::vector<std::string>& command) {
  const nlohmann::json j = {{"status", status_name(result.status)},
                            {"message", result.message},
                            {"wall_s", result.wall_s},
                            {"command", command}};
  core::write_file_atomic(folder / kStatusFile, j.dump(2) + "\n");
}

std::vector<std::string> engine_command(const CaseWriter& writer, const RunOptions& options) {
  std::vector<std::string> command;
  if (options.ranks > 1) {
    command = {"mpirun", "-np", std::to_string(options.ranks), "--bind-to", "none"};
    if (::geteuid() == 0) command.emplace_back("--allow-run-as-root");
  }
  // -screen to a file: -screen none crashes when a mesh is read (docs/engine.md).
  const std::vector<std::string> rest{options.engine.string(), "-in", writer.input(), "-log", kLog};
  command.insert(command.end(), rest.begin(), rest.end());
  return command;
}

void stop_group(pid_t pid) {
  ::kill(-pid, SIGTERM);
  for (int i = 0; i < 40; ++i) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ::kill(-pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
}

}  // namespace

std::string_view status_name(RunStatus status) {
  switch (status) {
    case RunStatus::finished:
      return "finished";
    case RunStatus::engine_missing:
      return "engine_missing";
    case RunStatus::engine_error:
      return "engine_error";
    case RunStatus::lost_atoms:
      return "lost_atoms";
    case RunStatus::timeout:
      return "timeout";
    case RunStatus::interrupted:
      return "interrupted";
    case RunStatus::crashed:
      return "crashed";
  }
  return "crashed";
}

std::string engine_error(const std::string& log_text) {
  std::istringstream lines(log_text);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.starts_with("ERROR")) {
      // "ERROR: message (file.cpp:123)" or "ERROR on proc 0: message (...)"
      const auto colon = line.find(':');
      std::string message = colon == std::string::npos ? line : line.substr(colon + 2);
      return message;
    }
  }
  return {};
}

namespace {

constexpr const char* kSegments = "segments.json";
constexpr int kKeepCheckpoints = 2;  // the newest may be refused (a full disk); then the one before

nlohmann::json segments_json(const std::vector<Segment>& segments) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& s : segments) {
    out.push_back({{"from_checkpoint", s.from_checkpoint},
                   {"wall_s", s.wall_s},
                   {"lost_wall_s", s.lost_wall_s},
                   {"ended", s.ended}});
  }
  return out;
}

std::vector<Segment> read_segments(const fs::path& work_dir) {
  std::vector<Segment> out;
  const auto j = nlohmann::json::parse(core::read_file_or_empty(work_dir / kSegments), nullptr, false);
  if (!j.is_array()) return out;
  for (const auto& s : j) {
    if (!s.is_object()) continue;
    out.push_back({s.value("from_checkpoint", 0), s.value("wall_s", 0.0), s.value("lost_wall_s", 0.0),
                   s.value("ended", std::string())});
  }
  return out;
}

double total_wall(const std::vector<Segment>& segments) {
  double sum = 0;
  for (const auto& s : segments) sum += s.wall_s;
  return sum;
}

// The engine wall time of the whole run when the runner first saw `checkpoint` complete
// (seen.json, written beside it then), or NAN when it never saw it.
double seen_at(const fs::path& checkpoint) {
  const auto j = nlohmann::json::parse(core::read_file_or_empty(checkpoint / "seen.json"), nullptr, false);
  return j.is_object() ? j.value("run_wall_s", NAN) : NAN;
}

// Takes over the newest good checkpoint of a folder of this case whose owner is gone: the
// folder becomes `staging`, and the segment that the kill ended is recorded. nullopt: none.
std::optional<Checkpoint> adopt_checkpoint(const fs::path& folder, const fs::path& staging,
                                           std::vector<Segment>& segments, const RunOptions& options) {
  const std::string case_name = folder.filename().string();
  for (const fs::path& dir : resumable_folders(folder)) {
    auto checkpoints = list_checkpoints(dir);
    std::optional<Checkpoint> good;
    for (auto it = checkpoints.rbegin(); it != checkpoints.rend() && !good; ++it) {
      if (const std::string problem = checkpoint_problem(*it, case_name); !problem.empty()) {
        if (options.say) options.say("checkpoint refused, not re-used: " + problem);
        std::error_code ignored;
        fs::remove_all(it->folder, ignored);
      } else {
        good = *it;
      }
    }
    if (!good) continue;
    segments = read_segments(dir);
    // A segment that ended without a word (kill -9, a reboot) is known from its heartbeat.
    const auto heartbeat = read_heartbeat(dir);
    if (heartbeat) stop_leftover_engine(*heartbeat);
    if (segments.empty()) segments.push_back({0, heartbeat ? heartbeat->wall_s : 0.0, 0, ""});
    Segment& last = segments.back();
    if (last.ended.empty()) {
      last.wall_s = std::max(last.wall_s, heartbeat ? heartbeat->wall_s : 0.0);
      last.ended = "killed";
    }
    if (const double at = seen_at(good->folder); std::isfinite(at)) {
      last.lost_wall_s = std::max(0.0, total_wall(segments) - at);
    }
    fs::remove_all(staging);
    fs::rename(dir, staging);
    good->folder = staging / good->folder.filename();
    return good;
  }
  return std::nullopt;
}

// Makes `staging` go on from `checkpoint`: its state.in becomes resume.in, the next request
// continues its numbering, the engine's earlier logs are kept under numbered names.
void prepare_resume(const fs::path& staging, const Checkpoint& checkpoint, int segment, const std::string& case_name,
                    const RunOptions& options) {
  fs::copy_file(checkpoint.folder / "state.in", staging / kResumeFile, fs::copy_options::overwrite_existing);
  request_checkpoint(staging, checkpoint.number, case_name);
  for (const char* output : {kLog, kScreen}) {
    std::error_code ignored;
    if (fs::exists(staging / output)) fs::rename(staging / output, staging / fmt::format("{}.{}", output, segment));
  }
  if (options.on_resume) options.on_resume(staging, checkpoint.folder);
}

// What one engine run of the case in `staging` did.
struct EngineRun {
  RunStatus status = RunStatus::crashed;
  std::string message;
  double wall_s = 0;
  bool done = false;  ///< the engine exited by itself (not stopped)
  int wait_status = 0;
};

// Checkpoint bookkeeping while the engine runs: requests, the newest one seen, pruning.
class CheckpointClock {
 public:
  CheckpointClock(const fs::path& staging, std::string case_name, const RunOptions& options, int done, double run_wall)
      : staging_(staging),
        case_name_(std::move(case_name)),
        options_(options),
        seen_(done),
        requested_(done),
        run_wall_before_(run_wall) {}

  [[nodiscard]] bool enabled() const { return options_.checkpoint_every_s > 0; }

  // Called about every second: asks for the next checkpoint when one is due, notes the ones
  // that appeared, and writes the heartbeat.
  void tick(double elapsed) {
    if (!enabled()) return;
    const auto all = list_checkpoints(staging_);
    if (!all.empty() && all.back().number > seen_) {
      seen_ = all.back().number;
      seen_wall_ = elapsed;
      if (requested_at_ >= 0) cycle_s_ = elapsed - requested_at_;
      requested_at_ = -1;
      const nlohmann::json seen = {{"run_wall_s", run_wall_before_ + elapsed}, {"segment_wall_s", elapsed}};
      core::write_file_atomic(all.back().folder / "seen.json", seen.dump() + "\n");
      prune_checkpoints(staging_, kKeepCheckpoints);
    }
    // Asked early by the time the last request took to be answered (the engine checks at the
    // end of each sample), so that checkpoints are at most checkpoint_every_s apart.
    const double lead = std::min(cycle_s_, options_.checkpoint_every_s / 2);
    if (requested_ == seen_ && elapsed - seen_wall_ >= options_.checkpoint_every_s - lead) request(elapsed);
    write_heartbeat(staging_,
                    {static_cast<long>(::getpid()), core::host_name(), engine_group_, elapsed, seen_, seen_wall_, 0});
  }

  // Asks for a checkpoint now (a last one before stopping); false when one is pending already.
  void request(double elapsed) {
    if (requested_ > seen_) return;
    requested_ = seen_ + 1;
    requested_at_ = elapsed;
    request_checkpoint(staging_, requested_, case_name_);
  }

  void set_engine_group(long group) { engine_group_ = group; }
  [[nodiscard]] int seen() const { return seen_; }
  /// Seconds one checkpoint request took to be answered (the time of one sample, about).
  [[nodiscard]] double cycle_s() const { return cycle_s_; }

 private:
  fs::path staging_;
  std::string case_name_;
  const RunOptions& options_;
  int seen_ = 0, requested_ = 0;
  long engine_group_ = 0;
  double seen_wall_ = 0, requested_at_ = -1, cycle_s_ = 0, run_wall_before_ = 0;
};

EngineRun run_engine(const fs::path& staging, const std::vector<std::string>& command, const RunOptions& options,
                     CheckpointClock& clock, double timeout_left_s) {
  EngineRun result;
  const auto start = Clock::now();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed: cannot start LIGGGHTS");
  if (pid == 0) {
    ::setpgid(0, 0);  // its own group, so that mpirun and all ranks stop together
    // If designer itself is killed (kill -9), the engine must not run on as an orphan.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() == 1) _exit(125);  // the parent died before prctl took effect
    if (::chdir(staging.c_str()) != 0) _exit(126);
    const int screen = ::open(kScreen, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(screen, 1);
    ::dup2(screen, 2);
    std::vector<char*> argv;
    for (const auto& word : command) argv.push_back(const_cast<char*>(word.c_str()));
    argv.push_back(nullptr);
    ::execvp(argv[0], argv.data());
    _exit(127);
  }
  ::setpgid(pid, pid);
  clock.set_engine_group(pid);

  auto last_progress = start;
  double last_checkpoint_wait = -1;  // >= 0: interrupted, waiting since then for a last checkpoint
  int seen_at_interrupt = 0;
  while (true) {
    const pid_t waited = ::waitpid(pid, &result.wait_status, WNOHANG);
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    if (waited == pid && core::interrupted()) {
      // The signal reached the engine too (scancel and Ctrl-C signal the whole job or
      // group), so its exit code says nothing about the case: an interrupted run, not a failed one.
      result.status = RunStatus::interrupted;
      result.message = "interrupted: the engine was stopped by the same signal";
      break;
    }
    if (waited == pid) {
      result.done = true;
      break;
    }
    if (core::interrupted()) {
      // A last checkpoint if the next sample is near, else the last periodic one stands.
      if (last_checkpoint_wait < 0 && clock.enabled() && clock.cycle_s() > 0 &&
          clock.cycle_s() <= options.checkpoint_grace_s) {
        last_checkpoint_wait = elapsed;
        seen_at_interrupt = clock.seen();
        clock.request(elapsed);
      }
      clock.tick(elapsed);
      const bool waiting = last_checkpoint_wait >= 0 && clock.seen() == seen_at_interrupt &&
                           elapsed - last_checkpoint_wait < options.checkpoint_grace_s;
      if (!waiting) {
        stop_group(pid);
        result.status = RunStatus::interrupted;
        result.message = clock.seen() > 0
                             ? fmt::format("interrupted: the engine was stopped; checkpoint {} is kept", clock.seen())
                             : "interrupted (Ctrl-C): the engine was stopped";
        break;
      }
    } else if (elapsed > timeout_left_s) {
      stop_group(pid);
      result.status = RunStatus::timeout;
      result.message = fmt::format("no result after {} s (time limit): the engine was stopped",
                                   core::format_number(options.timeout_s));
      break;
    }
    if (Clock::now() - last_progress > std::chrono::seconds(1)) {
      // The log, which the templates flush after every thermo line (thermo_modify flush
      // yes); the screen output is a fully buffered stdout that can lag minutes behind.
      if (options.on_progress) options.on_progress(elapsed, last_thermo_line(staging / kLog));
      if (options.watch) options.watch(staging);
      clock.tick(elapsed);
      last_progress = Clock::now();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  result.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  if (!result.done) return result;

  const std::string log = core::read_file_or_empty(staging / kLog) + core::read_file_or_empty(staging / kScreen);
  const std::string error = engine_error(log);
  const int code = result.wait_status;
  if (WIFEXITED(code) && WEXITSTATUS(code) == 127) {
    result.status = RunStatus::engine_missing;
    result.message = fmt::format("could not start {}", command.front());
  } else if (error.find("Lost atoms") != std::string::npos) {
    result.status = RunStatus::lost_atoms;
    result.message = error;
  } else if (!error.empty()) {
    result.status = RunStatus::engine_error;
    result.message = error;
  } else if (WIFSIGNALED(code)) {
    result.status = RunStatus::crashed;
    result.message = fmt::format("the engine died from signal {} (see {})", WTERMSIG(code), kScreen);
  } else if (!WIFEXITED(code) || WEXITSTATUS(code) != 0) {
    result.status = RunStatus::crashed;
    result.message = fmt::format("the engine exited with code {} (see {})", WEXITSTATUS(code), kScreen);
  } else {
    result.status = RunStatus::finished;
  }
  return result;
}

}  // namespace

RunResult run_case(const CaseWriter& writer, const fs::path& folder, const RunOptions& options) {
  if (fs::exists(folder / kStatusFile)) {
    RunResult cached = read_status(folder);
    if (cached.ok()) {
      cached.reused = true;
      cached.segments = read_segments(folder);
      return cached;
    }
  }
  RunResult result;
  result.folder = folder;
  if (!fs::exists(options.engine) || ::access(options.engine.c_str(), X_OK) != 0) {
    result.status = RunStatus::engine_missing;
    result.message = fmt::format(
        "LIGGGHTS engine {} not found (build it: cmake --build --preset release, or set "
        "DESIGNER_LIGGGHTS)",
        options.engine.string());
    return result;
  }

  fs::create_directories(folder.parent_path());
  const fs::path staging = core::staging_path(folder);
  const std::string case_name = folder.filename().string();
  const bool checkpointing = options.checkpoint_every_s > 0;
  if (checkpointing) {
    // A folder whose owner died on another node (a requeued cluster job) goes stale within
    // kStaleAfterS; one that stays fresh longer is a live run of the same case.
    const auto give_up = Clock::now() + std::chrono::duration<double>(kStaleAfterS + 60);
    bool said = false;
    while (const auto busy = busy_folder(folder)) {
      if (Clock::now() > give_up) {
        throw std::runtime_error(fmt::format(
            "another designer runs this case in {} (its heartbeat stays fresh); run again when it has stopped",
            busy->string()));
      }
      if (!said && options.say) {
        options.say(fmt::format("waiting: {} has a fresh heartbeat (a folder counts as abandoned after {:.0f} s)",
                                busy->string(), kStaleAfterS));
      }
      said = true;
      if (core::interrupted()) throw core::Interrupted{};
      std::this_thread::sleep_for(std::chrono::seconds(2));
    }
  }
  std::vector<Segment> segments;
  std::optional<Checkpoint> resume =
      checkpointing ? adopt_checkpoint(folder, staging, segments, options) : std::nullopt;
  // Staging folders of this case left by a killed designer (its pid is gone) are debris.
  core::remove_stale_staging(folder);
  if (!resume) {
    fs::remove_all(staging);
    segments.clear();
  }
  writer.write(staging);  // a resumed folder gets its inputs back as they were written
  const auto command = engine_command(writer, options);

  while (true) {
    int done_before = 0;
    if (resume) {
      done_before = resume->number;
      prepare_resume(staging, *resume, static_cast<int>(segments.size()), case_name, options);
      if (options.say) {
        const double lost = segments.empty() ? 0 : segments.back().lost_wall_s;
        options.say(fmt::format("resuming from checkpoint {} ({:.0f} s of engine time before it; {:.0f} s lost since)",
                                resume->number, total_wall(segments) - lost, lost));
      }
    }
    segments.push_back({done_before, 0, 0, ""});
    core::write_file_atomic(staging / kSegments, segments_json(segments).dump(2) + "\n");
    CheckpointClock clock(staging, case_name, options, done_before, total_wall(segments));
    const EngineRun ran = run_engine(staging, command, options, clock, options.timeout_s - total_wall(segments));
    segments.back().wall_s = ran.wall_s;
    segments.back().ended = ran.status == RunStatus::finished ? "finished" : std::string(status_name(ran.status));
    core::write_file_atomic(staging / kSegments, segments_json(segments).dump(2) + "\n");
    result.status = ran.status;
    result.message = ran.message;
    // A checkpoint the engine cannot start from (a full disk cut its restart file short) is
    // dropped, and the run goes on from the one before it, or from the start.
    if (resume && ran.done && ran.status == RunStatus::engine_error && clock.seen() == resume->number) {
      if (options.say)
        options.say(fmt::format("checkpoint {} did not start ({}): dropped", resume->number, ran.message));
      fs::remove_all(resume->folder);
      const auto older = list_checkpoints(staging);
      resume = older.empty() ? std::nullopt : std::optional<Checkpoint>(older.back());
      if (!resume) {
        fs::remove_all(staging);
        writer.write(staging);
      }
      continue;
    }
    break;
  }
  result.wall_s = total_wall(segments);
  result.segments = segments;
  write_status(staging, result, command);

  // An interrupted run with a checkpoint stays where the next run of the case finds it, from
  // this or any other node, at once.
  if (result.status == RunStatus::interrupted && !list_checkpoints(staging).empty()) {
    auto heartbeat = read_heartbeat(staging).value_or(Heartbeat{});
    heartbeat.released = true;
    write_heartbeat(staging, heartbeat);
    result.folder = staging;
    return result;
  }
  // A finished run needs its checkpoints no more (a failed one keeps them for the next try).
  if (result.ok()) prune_checkpoints(staging, 0);
  // Finished: into place. Otherwise kept beside it as <name>.failed, never as a result.
  const fs::path destination = result.ok() ? folder : fs::path(folder.string() + ".failed");
  fs::remove_all(destination);
  fs::rename(staging, destination);
  result.folder = destination;
  return result;
}

}  // namespace designer::dem
