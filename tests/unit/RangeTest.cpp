#include <gtest/gtest.h>

#include "designer/core/Error.hpp"
#include "designer/params/Range.hpp"

namespace {

using designer::params::parse_range;

TEST(Range, Forms) {
  EXPECT_EQ(parse_range("5:15", "--phi"), (std::vector<double>{5, 7.5, 10, 12.5, 15}));
  EXPECT_EQ(parse_range("5:15:5", "--phi"), (std::vector<double>{5, 10, 15}));
  EXPECT_EQ(parse_range("5:15:2.5", "--phi").size(), 5u);
  EXPECT_EQ(parse_range("5:15:4", "--phi"), (std::vector<double>{5, 9, 13}));
  EXPECT_EQ(parse_range("5:15@3", "--phi"), (std::vector<double>{5, 10, 15}));
  EXPECT_EQ(parse_range("38,50,65", "--dz-max"), (std::vector<double>{38, 50, 65}));
  EXPECT_EQ(parse_range("10", "--phi"), (std::vector<double>{10}));
  EXPECT_EQ(parse_range("10:10", "--phi"), (std::vector<double>{10}));
}

TEST(Range, RejectsWithTheSpecInTheMessage) {
  for (const char* bad : {"15:5", "5:15:0", "5:15:-1", "5:15@0", "5:15@2.5", "a:b", "5,,6", "", "5:15:1e-9"}) {
    try {
      (void)parse_range(bad, "--phi");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const designer::core::InputError& error) {
      EXPECT_NE(std::string(error.what()).find(std::string("--phi = \"") + bad + "\""), std::string::npos)
          << error.what();
    }
  }
}

}  // namespace
