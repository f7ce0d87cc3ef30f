#pragma once
// Reading the JSON records of the results tree (inside the study module only).

#include <filesystem>
#include <nlohmann/json.hpp>

namespace designer::study {

/// The record as an object, or null when it is missing or unreadable (a damaged or copied
/// tree): callers then treat the evaluation as not finished instead of failing the sweep.
[[nodiscard]] nlohmann::json read_json(const std::filesystem::path& file);

/// The number under `key`, or NaN when it is missing or not a number (null for "no value").
[[nodiscard]] double json_number(const nlohmann::json& j, const char* key);

/// The number as JSON, null when it is NaN or infinite (what json_number reads back as NaN).
[[nodiscard]] nlohmann::json number_or_null(double v);

}  // namespace designer::study
