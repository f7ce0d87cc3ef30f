#pragma once
// Reads the whitespace-separated tables our templates write with `fix print ... title`:
// a header line "# name1 name2 ..." (or without '#') and rows of numbers.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace designer::dem {

struct Table {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;  ///< columns[i] belongs to names[i]

  /// The column `name`; throws std::runtime_error naming the column if it is absent.
  [[nodiscard]] const std::vector<double>& column(const std::string& name) const;
  [[nodiscard]] size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
};

/// Throws std::runtime_error naming the file on a missing file or a malformed row.
[[nodiscard]] Table read_table(const std::filesystem::path& path);

}  // namespace designer::dem
