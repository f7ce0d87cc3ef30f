#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "designer/core/Text.hpp"
#include "designer/dem/Engine.hpp"

namespace {

using namespace designer;

// liggghts_help.txt is `liggghts-designer -h` of our build, captured once (the real engine
// is probed by the engine tests in CTest).
TEST(Engine, ReadsVersionStylesAndModelsFromTheHelp) {
  const auto help =
      core::read_text_file(std::filesystem::path(DESIGNER_SOURCE_DIR) / "tests/unit/liggghts_help.txt", "help");
  const auto info = dem::parse_engine_help(help);
  EXPECT_NE(info.version.find("LIGGGHTS-PUBLIC 3.8.0"), std::string::npos) << info.version;
  EXPECT_TRUE(info.has_superquadrics);
  for (const char* model : {"hertz", "hooke", "hooke/hysteresis"}) {
    EXPECT_NE(std::find(info.normal_models.begin(), info.normal_models.end(), model), info.normal_models.end())
        << model;
  }
  // Tangential models are a different section.
  EXPECT_EQ(std::find(info.normal_models.begin(), info.normal_models.end(), "history"), info.normal_models.end());
}

TEST(Engine, StockHelpWithoutSuperquadricsIsRecognised) {
  const auto info = dem::parse_engine_help(
      "LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled x)\n\n* Atom styles:\n\n"
      "atomic granular sphere\n\n* Normal models for pair gran:\n\nhertz hooke\n");
  EXPECT_FALSE(info.has_superquadrics);
  EXPECT_EQ(info.normal_models, (std::vector<std::string>{"hertz", "hooke"}));
}

TEST(Engine, MissingExecutableIsReportedNotThrown) {
  const auto info = dem::probe_engine("/nonexistent/liggghts");
  EXPECT_FALSE(info.found);
  EXPECT_NE(info.problem.find("not found"), std::string::npos);
}

}  // namespace
