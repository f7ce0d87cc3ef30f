#pragma once
// Content hashes that name cached results: equal inputs give equal names, so a finished
// run is found again and re-used instead of re-run.

#include <string>
#include <string_view>

namespace designer::core {

/// 16 hex digits of the 64-bit FNV-1a hash of `text` (stable across runs and machines).
[[nodiscard]] std::string content_hash(std::string_view text);

}  // namespace designer::core
