#include "designer/dem/Checkpoints.hpp"

#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "designer/core/StagingDir.hpp"
#include "designer/core/Text.hpp"

namespace designer::dem {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr const char* kPrefix = "checkpoint.";
constexpr const char* kRestart = "state.restart";
constexpr const char* kState = "state.in";

// The number of a checkpoint folder's name, or 0 for anything else (checkpoint.tmp).
int checkpoint_number(const fs::path& folder) {
  const std::string name = folder.filename().string();
  if (!name.starts_with(kPrefix)) return 0;
  const std::string digits = name.substr(std::string(kPrefix).size());
  if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) return 0;
  return std::atoi(digits.c_str());
}

bool process_gone(long pid, const std::string& host) {
  if (pid <= 0 || host != core::host_name()) return false;  // another node's process: unknown here
  return ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
}

// The owner named by a staging folder's name: ".<case>.partial-<pid>@<host>".
std::optional<std::pair<long, std::string>> owner_from_name(const fs::path& work_dir) {
  const std::string name = work_dir.filename().string();
  const auto at = name.find(".partial-");
  if (at == std::string::npos) return std::nullopt;
  char* end = nullptr;
  const long pid = std::strtol(name.c_str() + at + 9, &end, 10);
  return std::make_pair(pid, *end == '@' ? std::string(end + 1) : core::host_name());
}

// Staging folders of `destination`: ".<name>.partial-*".
std::vector<fs::path> staging_folders(const fs::path& destination) {
  std::vector<fs::path> out;
  const std::string prefix = fmt::format(".{}.partial-", destination.filename().string());
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(destination.parent_path(), ec)) {
    if (entry.is_directory() && entry.path().filename().string().starts_with(prefix)) out.push_back(entry.path());
  }
  return out;
}

}  // namespace

std::vector<Checkpoint> list_checkpoints(const fs::path& work_dir) {
  std::vector<Checkpoint> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(work_dir, ec)) {
    const int number = checkpoint_number(entry.path());
    if (number > 0 && fs::exists(entry.path() / kRestart) && fs::exists(entry.path() / kState)) {
      out.push_back({number, entry.path()});
    }
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.number < b.number; });
  return out;
}

std::string checkpoint_problem(const Checkpoint& c, const std::string& case_name) {
  const std::string state = core::read_file_or_empty(c.folder / kState);
  const std::string header = fmt::format("# checkpoint {} of case {}:", c.number, case_name);
  if (!state.starts_with(header)) {
    const std::string first = state.substr(0, state.find('\n'));
    return fmt::format("{} is not a checkpoint of case {} (its state.in begins '{}')", c.folder.string(), case_name,
                       first.substr(0, 120));
  }
  if (state.find(fmt::format("variable checkpoint_done equal {}\n", c.number)) == std::string::npos) {
    return fmt::format("{}: state.in is incomplete (no checkpoint_done line)", c.folder.string());
  }
  std::error_code ec;
  if (fs::file_size(c.folder / kRestart, ec) == 0 || ec) {
    return fmt::format("{}: the restart file is empty or unreadable", c.folder.string());
  }
  return {};
}

void prune_checkpoints(const fs::path& work_dir, int keep) {
  const auto all = list_checkpoints(work_dir);
  std::error_code ignored;
  for (size_t i = 0; i + static_cast<size_t>(keep) < all.size(); ++i) fs::remove_all(all[i].folder, ignored);
  fs::remove_all(work_dir / "checkpoint.tmp", ignored);
}

void request_checkpoint(const fs::path& work_dir, int number, const std::string& case_name) {
  core::write_file_atomic(work_dir / kCheckpointRequest,
                          fmt::format("# written by designer: the checkpoint the engine is asked for\n"
                                      "variable checkpoint_request equal {}\nvariable checkpoint_case string {}\n",
                                      number, case_name));
}

void write_heartbeat(const fs::path& work_dir, const Heartbeat& h) {
  const json j = {{"pid", h.pid},
                  {"host", h.host},
                  {"engine_group", h.engine_group},
                  {"wall_s", h.wall_s},
                  {"checkpoint", h.checkpoint},
                  {"checkpoint_wall_s", h.checkpoint_wall_s},
                  {"released", h.released}};
  core::write_file_atomic(work_dir / kHeartbeat, j.dump() + "\n");
}

std::optional<Heartbeat> read_heartbeat(const fs::path& work_dir) {
  const auto j = json::parse(core::read_file_or_empty(work_dir / kHeartbeat), nullptr, false);
  if (j.is_discarded() || !j.is_object()) return std::nullopt;
  Heartbeat h;
  h.pid = j.value("pid", 0L);
  h.host = j.value("host", std::string());
  h.engine_group = j.value("engine_group", 0L);
  h.wall_s = j.value("wall_s", 0.0);
  h.checkpoint = j.value("checkpoint", 0);
  h.checkpoint_wall_s = j.value("checkpoint_wall_s", 0.0);
  h.released = j.value("released", false);
  std::error_code ec;
  const auto written = fs::last_write_time(work_dir / kHeartbeat, ec);
  if (!ec) h.age_s = std::chrono::duration<double>(fs::file_time_type::clock::now() - written).count();
  return h;
}

void stop_leftover_engine(const Heartbeat& h) {
  if (h.engine_group <= 0 || h.host != core::host_name()) return;
  const auto group = static_cast<pid_t>(h.engine_group);
  if (::kill(-group, 0) != 0) return;
  ::kill(-group, SIGKILL);
  for (int i = 0; i < 100 && ::kill(-group, 0) == 0; ++i) ::usleep(100000);
}

bool owner_gone(const fs::path& work_dir) {
  if (const auto h = read_heartbeat(work_dir)) {
    return h->released || process_gone(h->pid, h->host) || h->age_s > kStaleAfterS;
  }
  // No heartbeat yet (the case was being written): the folder's name says who.
  const auto owner = owner_from_name(work_dir);
  if (!owner) return true;
  if (process_gone(owner->first, owner->second)) return true;
  std::error_code ec;
  const auto written = fs::last_write_time(work_dir, ec);
  return !ec && std::chrono::duration<double>(fs::file_time_type::clock::now() - written).count() > kStaleAfterS;
}

std::vector<fs::path> resumable_folders(const fs::path& destination) {
  std::vector<std::pair<fs::file_time_type, fs::path>> found;
  auto consider = [&](const fs::path& dir) {
    const auto checkpoints = list_checkpoints(dir);
    if (checkpoints.empty()) return;
    std::error_code ec;
    found.emplace_back(fs::last_write_time(checkpoints.back().folder, ec), dir);
  };
  for (const auto& dir : staging_folders(destination)) {
    if (owner_gone(dir)) consider(dir);
  }
  const fs::path failed = destination.string() + ".failed";
  if (fs::is_directory(failed)) consider(failed);
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<fs::path> out;
  for (const auto& [time, dir] : found) out.push_back(dir);
  return out;
}

std::optional<fs::path> busy_folder(const fs::path& destination) {
  const fs::path mine = core::staging_path(destination);
  for (const auto& dir : staging_folders(destination)) {
    if (dir != mine && !owner_gone(dir)) return dir;
  }
  return std::nullopt;
}

}  // namespace designer::dem
