#include "designer/dem/Table.hpp"

#include <fmt/format.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace designer::dem {

const std::vector<double>& Table::column(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return columns[i];
  }
  throw std::runtime_error(fmt::format("table has no column \"{}\"", name));
}

Table read_table(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot read the engine's output table", path.string()));
  Table table;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    std::istringstream words(line);
    if (table.names.empty()) {
      std::string word;
      while (words >> word) {
        if (word != "#") table.names.push_back(word);
      }
      table.columns.resize(table.names.size());
      continue;
    }
    std::vector<double> row;
    double value = 0;
    while (words >> value) row.push_back(value);
    if (row.empty()) continue;
    if (row.size() != table.names.size()) {
      // A run stopped mid-write leaves a short last row; anything else is malformed.
      if (in.peek() == std::char_traits<char>::eof()) break;
      throw std::runtime_error(fmt::format("{}:{}: expected {} numbers", path.string(), number, table.names.size()));
    }
    for (size_t i = 0; i < row.size(); ++i) table.columns[i].push_back(row[i]);
  }
  return table;
}

}  // namespace designer::dem
