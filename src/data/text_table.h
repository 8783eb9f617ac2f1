#pragma once
/// \file
/// Line-by-line parsing of the numeric text files of the datasets (poses, times, calib,
/// ground-truth csv). Every malformed value is reported with file, line number and column.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string_view>
#include <vector>

namespace lidarpr::data {

/// Calls `visit(line_number, line)` for every line of `path` (1-based numbers, the line
/// without its end-of-line characters). Throws lidarpr::Error when the file cannot be read.
void for_each_line(const std::filesystem::path& path,
                   const std::function<void(std::size_t, std::string_view)>& visit);

/// True for lines with only whitespace.
bool is_blank(std::string_view line);

/// Fields separated by whitespace, or by commas (surrounding whitespace trimmed).
std::vector<std::string_view> split_fields(std::string_view line, bool comma_separated);

/// Where a value comes from, for messages: "<file>:<line>".
struct TextLocation {
  const std::filesystem::path* file;
  std::size_t line;
};

/// Parses a whole field as a double ("nan" and "inf" are accepted: callers decide).
double parse_double(std::string_view field, const TextLocation& at, std::size_t column);
/// Parses a whole field as a signed 64-bit integer.
std::int64_t parse_int64(std::string_view field, const TextLocation& at, std::size_t column);

/// Splits `line` and checks it has exactly `count` fields, then parses them as doubles.
std::vector<double> parse_doubles(std::string_view line, std::size_t count, bool comma_separated,
                                  const TextLocation& at, std::string_view layout);

}  // namespace lidarpr::data
