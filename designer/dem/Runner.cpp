#include "designer/dem/Runner.hpp"

#include "designer/core/StagingDir.hpp"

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

std::string read_or_empty(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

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
  const auto j = nlohmann::json::parse(read_or_empty(folder / kStatusFile), nullptr, false);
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

RunResult run_case(const CaseWriter& writer, const fs::path& folder, const RunOptions& options) {
  if (fs::exists(folder / kStatusFile)) {
    RunResult cached = read_status(folder);
    if (cached.ok()) {
      cached.reused = true;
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

  // Staging folders of this case left by a killed designer (its pid is gone) are debris.
  core::remove_stale_staging(folder);
  const fs::path staging = core::staging_path(folder);
  fs::create_directories(folder.parent_path());
  fs::remove_all(staging);
  writer.write(staging);
  const auto command = engine_command(writer, options);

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

  int wait_status = 0;
  auto last_progress = start;
  bool done = false;
  while (!done) {
    const pid_t waited = ::waitpid(pid, &wait_status, WNOHANG);
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    if (waited == pid && core::interrupted()) {
      // The signal reached the engine too (scancel and Ctrl-C signal the whole job or
      // group), so its exit code says nothing about the case: an interrupted run, not a failed one.
      result.status = RunStatus::interrupted;
      result.message = "interrupted: the engine was stopped by the same signal";
      break;
    } else if (waited == pid) {
      done = true;
    } else if (core::interrupted()) {
      stop_group(pid);
      result.status = RunStatus::interrupted;
      result.message = "interrupted (Ctrl-C): the engine was stopped";
      break;
    } else if (elapsed > options.timeout_s) {
      stop_group(pid);
      result.status = RunStatus::timeout;
      result.message = fmt::format("no result after {} s (time limit): the engine was stopped",
                                   core::format_number(options.timeout_s));
      break;
    } else {
      if (Clock::now() - last_progress > std::chrono::seconds(1)) {
        // The log, which the templates flush after every thermo line (thermo_modify flush
        // yes); the screen output is a fully buffered stdout that can lag minutes behind.
        if (options.on_progress) options.on_progress(elapsed, last_thermo_line(staging / kLog));
        if (options.watch) options.watch(staging);
        last_progress = Clock::now();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  result.wall_s = std::chrono::duration<double>(Clock::now() - start).count();

  if (done) {
    const std::string log = read_or_empty(staging / kLog) + read_or_empty(staging / kScreen);
    const std::string error = engine_error(log);
    if (WIFEXITED(wait_status) && WEXITSTATUS(wait_status) == 127) {
      result.status = RunStatus::engine_missing;
      result.message = fmt::format("could not start {}", command.front());
    } else if (error.find("Lost atoms") != std::string::npos) {
      result.status = RunStatus::lost_atoms;
      result.message = error;
    } else if (!error.empty()) {
      result.status = RunStatus::engine_error;
      result.message = error;
    } else if (WIFSIGNALED(wait_status)) {
      result.status = RunStatus::crashed;
      result.message = fmt::format("the engine died from signal {} (see {})", WTERMSIG(wait_status), kScreen);
    } else if (!WIFEXITED(wait_status) || WEXITSTATUS(wait_status) != 0) {
      result.status = RunStatus::crashed;
      result.message = fmt::format("the engine exited with code {} (see {})", WEXITSTATUS(wait_status), kScreen);
    } else {
      result.status = RunStatus::finished;
    }
  }
  write_status(staging, result, command);

  // Finished: into place. Otherwise kept beside it as <name>.failed, never as a result.
  const fs::path destination = result.ok() ? folder : fs::path(folder.string() + ".failed");
  fs::remove_all(destination);
  fs::rename(staging, destination);
  result.folder = destination;
  return result;
}

}  // namespace designer::dem
