#pragma once
// Reading the JSON records of the results tree (inside the study module only).

#include <filesystem>
#include <nlohmann/json.hpp>

namespace designer::study {

/// The record as an object, or null when it is missing or unreadable (a damaged or copied
/// tree): callers then treat the evaluation as not finished instead of failing the sweep.
[[nodiscard]] nlohmann::json read_json(const std::filesystem::path& file);

}  // namespace designer::study
