#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <fstream>
#include <thread>

#include "designer/core/Error.hpp"
#include "designer/core/StagingDir.hpp"
#include "designer/core/Workers.hpp"

namespace {

using namespace designer::core;
using namespace std::chrono_literals;

// The watchdog is tested with a stand-in operation that hangs (a sleep); the real CAD
// operations run under it in the geometry tests.
TEST(Workers, HungOperationIsKilledAndNamed) {
  const auto start = std::chrono::steady_clock::now();
  try {
    (void)run_workers(
        {{"slow",
          [](const OperationLog& log) { log.run("fuse of doom", 0.3, [] { std::this_thread::sleep_for(30s); }); }},
         {"fast", [](const OperationLog&) {}}},
        60s);
    FAIL() << "expected a DesignError";
  } catch (const DesignError& error) {
    EXPECT_NE(std::string(error.what()).find("slow: operation 'fuse of doom' did not finish within its time limit"),
              std::string::npos)
        << error.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
}

TEST(Workers, FailureAndCrashAreReportedPerWorker) {
  try {
    (void)run_workers({{"thrower", [](const OperationLog&) { throw std::runtime_error("no solid"); }},
                       {"crasher", [](const OperationLog&) { std::raise(SIGSEGV); }}},
                      60s);
    FAIL();
  } catch (const DesignError& error) {
    const std::string text = error.what();
    EXPECT_NE(text.find("thrower: no solid"), std::string::npos) << text;
    EXPECT_NE(text.find("crasher: crashed with signal 11"), std::string::npos) << text;
  }
}

TEST(Workers, RunInParallel) {
  const auto start = std::chrono::steady_clock::now();
  const auto results = run_workers({{"a", [](const OperationLog&) { std::this_thread::sleep_for(400ms); }},
                                    {"b", [](const OperationLog&) { std::this_thread::sleep_for(400ms); }}},
                                   60s);
  EXPECT_EQ(results.size(), 2u);
  EXPECT_LT(std::chrono::steady_clock::now() - start, 750ms);
}

TEST(StagingDir, NothingAppearsUnlessCommitted) {
  const auto out = std::filesystem::temp_directory_path() / "designer-staging-test";
  std::filesystem::remove_all(out);
  {
    StagingDir staging(out);
    std::ofstream(staging.path() / "half.txt") << "x";
  }
  EXPECT_FALSE(std::filesystem::exists(out));
  {
    StagingDir staging(out);
    std::ofstream(staging.path() / "whole.txt") << "x";
    staging.commit();
  }
  EXPECT_TRUE(std::filesystem::exists(out / "whole.txt"));
  {
    StagingDir staging(out);  // replacing an existing folder
    std::ofstream(staging.path() / "new.txt") << "y";
    staging.commit();
  }
  EXPECT_TRUE(std::filesystem::exists(out / "new.txt"));
  EXPECT_FALSE(std::filesystem::exists(out / "whole.txt"));
  std::filesystem::remove_all(out);
}

TEST(StagingDir, DebrisOfADeadProcessOfThisHostIsRemovedOthersAreKept) {
  namespace fs = std::filesystem;
  const fs::path parent = fs::temp_directory_path() / ("designer-stale-test-" + std::to_string(::getpid()));
  fs::remove_all(parent);
  fs::create_directories(parent);
  const pid_t dead = ::fork();
  if (dead == 0) _exit(0);
  ::waitpid(dead, nullptr, 0);  // its pid is free now: a killed designer's
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  const fs::path mine = staging_path(parent / "case");
  const fs::path killed = parent / (".case.partial-" + std::to_string(dead) + "@" + host);
  const fs::path old_style = parent / (".case.partial-" + std::to_string(dead));
  const fs::path other_node = parent / (".case.partial-" + std::to_string(dead) + "@another-node");
  const fs::path alive = parent / (".case.partial-" + std::to_string(::getppid()) + "@" + host);
  const fs::path other_case = parent / (".other.partial-" + std::to_string(dead) + "@" + host);
  for (const auto& p : {mine, killed, old_style, other_node, alive, other_case}) fs::create_directories(p);
  remove_stale_staging(parent / "case");
  EXPECT_FALSE(fs::exists(killed));
  EXPECT_FALSE(fs::exists(old_style));
  EXPECT_TRUE(fs::exists(mine));        // this process's own
  EXPECT_TRUE(fs::exists(other_node));  // maybe alive on a node of a shared file system
  EXPECT_TRUE(fs::exists(alive));
  EXPECT_TRUE(fs::exists(other_case));
  fs::remove_all(parent);
}

}  // namespace
