#include "designer/core/Hash.hpp"

#include <fmt/format.h>
#include <cstdint>

namespace designer::core {

std::string content_hash(std::string_view text) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (const unsigned char c : text) {
    hash ^= c;
    hash *= 0x100000001b3ULL;
  }
  return fmt::format("{:016x}", hash);
}

}  // namespace designer::core
