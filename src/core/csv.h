#pragma once
/// \file
/// The plain CSV that lidarpr writes and reads back (curves, published numbers): cells
/// separated by commas, no quoting, one record per line.

#include <string>
#include <vector>

namespace lidarpr {

/// The cells of one line; a trailing comma ends with an empty cell ("a,b," -> a, b, "").
std::vector<std::string> split_csv_line(const std::string& line);

}  // namespace lidarpr
