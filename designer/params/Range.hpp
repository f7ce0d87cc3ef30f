#pragma once
// Value lists for sweeps, written the same way on the command line and in study files:
//   "a:b"       kDefaultRangePoints evenly spaced values from a to b (both included)
//   "a:b:step"  a, a+step, ... up to b (b included when it falls on the grid)
//   "a:b@n"     n evenly spaced values from a to b
//   "x,y,z"     exactly these values

#include <string>
#include <string_view>
#include <vector>

namespace designer::params {

inline constexpr int kDefaultRangePoints = 5;
inline constexpr int kMaxRangePoints = 1000;

/// The values of a range spec; throws core::InputError naming `where` and the spec.
[[nodiscard]] std::vector<double> parse_range(std::string_view spec, std::string_view where);

}  // namespace designer::params
