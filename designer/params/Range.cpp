#include "designer/params/Range.hpp"

#include <fmt/format.h>

#include <cmath>

#include "designer/core/Error.hpp"
#include "designer/core/Text.hpp"

namespace designer::params {
namespace {

std::string_view trim(std::string_view text) {
  while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
  while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
  return text;
}

}  // namespace

std::vector<double> parse_range(std::string_view spec, std::string_view where) {
  const auto fail = [&](std::string_view why) -> core::InputError {
    return core::InputError(std::string(where),
                            fmt::format("= \"{}\": {} (write a:b, a:b:step, a:b@n or x,y,z)", spec, why));
  };
  const auto number = [&](std::string_view text) {
    text = trim(text);
    const auto value = core::parse_number(text);
    if (!value || !std::isfinite(*value)) throw fail(fmt::format("'{}' is not a number", text));
    return *value;
  };

  std::vector<double> values;
  if (spec.find(':') == std::string_view::npos) {
    size_t start = 0;
    for (;;) {
      const size_t comma = spec.find(',', start);
      values.push_back(number(spec.substr(start, comma - start)));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (values.size() > kMaxRangePoints) throw fail(fmt::format("more than {} values", kMaxRangePoints));
    return values;
  }

  const size_t colon = spec.find(':');
  const double a = number(spec.substr(0, colon));
  std::string_view rest = spec.substr(colon + 1);
  int points = kDefaultRangePoints;
  double step = 0;
  if (const size_t at = rest.find('@'); at != std::string_view::npos) {
    const double n = number(rest.substr(at + 1));
    if (n < 1 || n != std::floor(n) || n > kMaxRangePoints) {
      throw fail(fmt::format("the point count after @ must be a whole number from 1 to {}", kMaxRangePoints));
    }
    points = static_cast<int>(n);
    rest = rest.substr(0, at);
  } else if (const size_t second = rest.find(':'); second != std::string_view::npos) {
    step = number(rest.substr(second + 1));
    if (step <= 0) throw fail("the step must be > 0");
    rest = rest.substr(0, second);
  }
  const double b = number(rest);
  if (b < a) throw fail("the end must be >= the start");
  if (step > 0) {
    // Tolerate rounding so that 5:15:2.5 ends exactly at 15.
    const double count = std::floor((b - a) / step + 1e-9);
    if (count + 1 > kMaxRangePoints) throw fail(fmt::format("more than {} values", kMaxRangePoints));
    for (int i = 0; i <= static_cast<int>(count); ++i) values.push_back(a + i * step);
    return values;
  }
  if (points == 1 || a == b) return {a};
  for (int i = 0; i < points; ++i) values.push_back(a + (b - a) * i / (points - 1));
  return values;
}

}  // namespace designer::params
