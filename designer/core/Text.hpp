#pragma once
// Small text helpers shared by all modules: number formatting that round-trips and
// reads well in messages and generated files, and atomic file writes.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace designer::core {

/// Shortest decimal text that reads back to the same double ("35", "0.3", "1e-06").
[[nodiscard]] std::string format_number(double value);

/// The number that is the whole text ("35", "-1e-3", "inf"), or nothing: no blanks, no
/// trailing characters. Callers add their own limits (finite, whole, in range).
[[nodiscard]] std::optional<double> parse_number(std::string_view text);

/// Write a file under a temporary name in the same folder and rename it into place, so that
/// a reader never sees half a file. Throws std::runtime_error naming the path on failure.
void write_file_atomic(const std::filesystem::path& path, std::string_view content);

/// The word in single quotes for /bin/sh ("it's" -> 'it'\''s').
[[nodiscard]] std::string shell_quote(std::string_view word);

/// Whole file as text, or "" when it is missing or unreadable (a record that may not exist yet).
[[nodiscard]] std::string read_file_or_empty(const std::filesystem::path& path);

/// Whole file as text; throws InputError naming the path if it is missing or unreadable.
[[nodiscard]] std::string read_text_file(const std::filesystem::path& path, std::string_view what);

}  // namespace designer::core
