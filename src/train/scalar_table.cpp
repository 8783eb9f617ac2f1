#include "train/scalar_table.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "core/csv.h"
#include "core/error.h"

namespace lidarpr::train {

ScalarTable::ScalarTable(std::vector<std::string> columns) : columns_(std::move(columns)) {}

void ScalarTable::add_row(std::vector<double> values) {
  LIDARPR_CHECK(values.size() == columns_.size(), "row of {} values for {} columns", values.size(),
                columns_.size());
  rows_.push_back(std::move(values));
}

std::size_t ScalarTable::index_of(const std::string& name) const {
  const auto it = std::find(columns_.begin(), columns_.end(), name);
  LIDARPR_CHECK(it != columns_.end(), "no column '{}'", name);
  return static_cast<std::size_t>(it - columns_.begin());
}

std::vector<double> ScalarTable::column(const std::string& name) const {
  const std::size_t c = index_of(name);
  std::vector<double> values;
  values.reserve(rows_.size());
  for (const auto& row : rows_) values.push_back(row[c]);
  return values;
}

void ScalarTable::drop_rows_after(const std::string& name, double limit) {
  const std::size_t c = index_of(name);
  rows_.erase(
      std::remove_if(rows_.begin(), rows_.end(), [&](const auto& row) { return row[c] > limit; }),
      rows_.end());
}

std::string ScalarTable::to_csv() const {
  std::string out = fmt::format("{}\n", fmt::join(columns_, ","));
  for (const auto& row : rows_) {
    for (std::size_t c = 0; c < row.size(); ++c) {
      if (c > 0) out += ',';
      out += std::isnan(row[c]) ? std::string("nan") : fmt::format("{:.9g}", row[c]);
    }
    out += '\n';
  }
  return out;
}

ScalarTable ScalarTable::from_csv(const std::string& text, const std::vector<std::string>& columns,
                                  const std::string& origin) {
  ScalarTable table(columns);
  std::istringstream stream(text);
  std::string line;
  std::size_t number = 0;
  while (std::getline(stream, line)) {
    ++number;
    if (number == 1) {
      if (split_csv_line(line) != columns) {
        fail("{}:1: header '{}' differs from the expected '{}'", origin, line,
             fmt::join(columns, ","));
      }
      continue;
    }
    if (line.empty()) continue;
    const auto parts = split_csv_line(line);
    if (parts.size() != columns.size()) {
      fail("{}:{}: {} values, expected {}", origin, number, parts.size(), columns.size());
    }
    std::vector<double> values;
    for (const auto& part : parts) {
      if (part == "nan") {
        values.push_back(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      char* end = nullptr;
      const double value = std::strtod(part.c_str(), &end);
      if (part.empty() || end != part.c_str() + part.size()) {
        fail("{}:{}: '{}' is not a number", origin, number, part);
      }
      values.push_back(value);
    }
    table.add_row(std::move(values));
  }
  if (number == 0)
    fail("{}: empty file, expected the header '{}'", origin, fmt::join(columns, ","));
  return table;
}

}  // namespace lidarpr::train
