#pragma once

#include <vector>

#include "designer/core/Error.hpp"
#include "designer/params/FeedZoneSpec.hpp"

namespace designer::params {

/// Every problem of a design, each naming the key, its value and the allowed range. Empty
/// when the design can be built. Relations between keys are only checked once each key is
/// valid on its own, so that one bad value gives one message.
[[nodiscard]] std::vector<core::Issue> validate(const FeedZoneSpec& spec);

}  // namespace designer::params
