#pragma once
/// \file
/// The CSV that lidarpr writes and reads back (curves, published numbers): cells separated
/// by commas, one record per line. Reading also takes what spreadsheets and pandas write
/// (RFC 4180): a cell in double quotes may hold commas, and "" inside it is one quote.

#include <string>
#include <vector>

namespace lidarpr {

/// The cells of one line; a trailing comma ends with an empty cell ("a,b," -> a, b, "").
/// Quoted cells lose their quotes ("\"a,b\",c" -> a,b and c). Throws lidarpr::Error for a
/// quote that is not closed on the line, or text between a closing quote and the comma.
std::vector<std::string> split_csv_line(const std::string& line);

/// `text` without a leading UTF-8 byte-order mark (spreadsheets write one).
std::string without_byte_order_mark(const std::string& text);

}  // namespace lidarpr
