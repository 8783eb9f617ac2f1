#include "core/csv.h"

#include "core/error.h"

namespace lidarpr {

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::size_t i = 0;
  while (true) {
    cell.clear();
    if (i < line.size() && line[i] == '"') {
      const std::size_t opened = i++;
      while (true) {
        if (i >= line.size()) {
          fail("the quote opened at column {} is not closed on its line", opened + 1);
        }
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            cell += '"';
            i += 2;
            continue;
          }
          ++i;
          break;
        }
        cell += line[i++];
      }
      if (i < line.size() && line[i] != ',') {
        fail("column {}: text after the closing quote of a cell (expected a comma)", i + 1);
      }
    } else {
      const std::size_t comma = line.find(',', i);
      const std::size_t end = comma == std::string::npos ? line.size() : comma;
      cell = line.substr(i, end - i);
      i = end;
    }
    cells.push_back(cell);
    if (i >= line.size()) break;
    ++i;  // the comma; a trailing one leaves an empty last cell
    if (i == line.size()) {
      cells.emplace_back();
      break;
    }
  }
  if (line.empty()) cells.clear();
  return cells;
}

std::string without_byte_order_mark(const std::string& text) {
  return text.rfind("\xEF\xBB\xBF", 0) == 0 ? text.substr(3) : text;
}

}  // namespace lidarpr
