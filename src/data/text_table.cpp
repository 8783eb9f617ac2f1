#include "data/text_table.h"

#include <charconv>
#include <fstream>
#include <string>

#include "core/error.h"

namespace lidarpr::data {

void for_each_line(const std::filesystem::path& path,
                   const std::function<void(std::size_t, std::string_view)>& visit) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    fail("file {} does not exist or is not a regular file", path.string());
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot open {}", path.string());
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    std::string_view view(line);
    while (!view.empty() && (view.back() == '\r' || view.back() == '\n')) view.remove_suffix(1);
    visit(number, view);
  }
  if (in.bad()) fail("error while reading {} after line {}", path.string(), number);
}

bool is_blank(std::string_view line) {
  return line.find_first_not_of(" \t\r\n") == std::string_view::npos;
}

std::vector<std::string_view> split_fields(std::string_view line, bool comma_separated) {
  std::vector<std::string_view> fields;
  auto trim = [](std::string_view text) {
    const auto begin = text.find_first_not_of(" \t");
    if (begin == std::string_view::npos) return std::string_view{};
    const auto end = text.find_last_not_of(" \t");
    return text.substr(begin, end - begin + 1);
  };
  if (comma_separated) {
    std::size_t start = 0;
    while (true) {
      const auto comma = line.find(',', start);
      fields.push_back(
          trim(line.substr(start, comma == std::string_view::npos ? comma : comma - start)));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    return fields;
  }
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t begin = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > begin) fields.push_back(line.substr(begin, i - begin));
  }
  return fields;
}

double parse_double(std::string_view field, const TextLocation& at, std::size_t column) {
  double value = 0;
  const char* begin = field.data();
  const char* end = begin + field.size();
  if (begin != end && *begin == '+') ++begin;
  const auto [next, error] = std::from_chars(begin, end, value);
  if (error != std::errc() || next != end || begin == end) {
    fail("{}:{}: column {}: '{}' is not a number", at.file->string(), at.line, column, field);
  }
  return value;
}

std::int64_t parse_int64(std::string_view field, const TextLocation& at, std::size_t column) {
  std::int64_t value = 0;
  const char* begin = field.data();
  const char* end = begin + field.size();
  if (begin != end && *begin == '+') ++begin;
  const auto [next, error] = std::from_chars(begin, end, value);
  if (error != std::errc() || next != end || begin == end) {
    fail("{}:{}: column {}: '{}' is not an integer", at.file->string(), at.line, column, field);
  }
  return value;
}

std::vector<double> parse_doubles(std::string_view line, std::size_t count, bool comma_separated,
                                  const TextLocation& at, std::string_view layout) {
  const auto fields = split_fields(line, comma_separated);
  if (fields.size() != count) {
    fail("{}:{}: expected {} values ({}), got {}", at.file->string(), at.line, count, layout,
         fields.size());
  }
  std::vector<double> values(count);
  for (std::size_t i = 0; i < count; ++i) values[i] = parse_double(fields[i], at, i + 1);
  return values;
}

}  // namespace lidarpr::data
