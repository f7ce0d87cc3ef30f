#include "designer/core/Error.hpp"

#include <fmt/format.h>

namespace designer::core {
namespace {

std::string join_issues(const std::vector<Issue>& issues) {
  std::string text;
  for (const auto& issue : issues) {
    if (!text.empty()) text += '\n';
    text += issue.to_string();
  }
  return text;
}

}  // namespace

std::string Issue::to_string() const {
  // "barrel.d_mm = 0 mm: must be > 0" reads naturally when the message starts with "=".
  if (!message.empty() && message.front() == '=') return fmt::format("{} {}", where, message);
  return fmt::format("{}: {}", where, message);
}

InputError::InputError(std::vector<Issue> issues)
    : std::runtime_error(join_issues(issues)), issues_(std::move(issues)) {}

InputError::InputError(std::string where, std::string message)
    : InputError(std::vector<Issue>{Issue{std::move(where), std::move(message)}}) {}

}  // namespace designer::core
