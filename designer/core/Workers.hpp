#pragma once
// Runs independent pieces of work in child processes, in parallel, under a watchdog.
//
// Why processes: OpenCASCADE booleans can hang for minutes on unlucky input and cannot be
// interrupted from another thread. A child process can be killed; the supervisor then
// names the operation that hung. Children also give us the machine's second core for free
// (barrel and screw are independent) and isolate a crash in a CAD kernel.
// Children communicate only through files they write and one status pipe.

#include <chrono>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace designer::core {

/// What a worker says about the long operation it is in, so that the supervisor can
/// enforce a time limit per operation and name the one that hung.
class OperationLog {
 public:
  explicit OperationLog(int fd = -1) : fd_(fd) {}

  void begin(std::string_view operation, double limit_s) const;
  void end() const;

  /// Runs `body` as one named operation with its own time limit.
  template <class Body>
  decltype(auto) run(std::string_view operation, double limit_s, Body&& body) const {
    begin(operation, limit_s);
    struct End {
      const OperationLog* log;
      ~End() { log->end(); }
    } end_guard{this};
    return body();
  }

 private:
  int fd_;
};

struct WorkerTask {
  std::string name;
  std::function<void(const OperationLog&)> body;  ///< throws to fail the worker
};

struct WorkerResult {
  std::string name;
  double wall_s = 0;
  double cpu_s = 0;
  long max_rss_kib = 0;  ///< peak resident memory of the child
};

/// Runs all tasks at once, each in its own child process, and waits for them. Throws
/// DesignError with the worker's message if one fails, crashes, or overruns the limit of
/// the operation it is in (all other workers are then killed). `total_limit` bounds the
/// time between operations too.
std::vector<WorkerResult> run_workers(std::vector<WorkerTask> tasks, std::chrono::duration<double> total_limit);

}  // namespace designer::core
