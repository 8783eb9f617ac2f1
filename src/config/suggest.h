#pragma once
/// \file
/// "Did you mean ...?" for misspelt keys and names.

#include <optional>
#include <string>
#include <vector>

namespace lidarpr::config {

/// Edit distance with adjacent transpositions (optimal string alignment).
std::size_t edit_distance(const std::string& a, const std::string& b);

/// The candidate closest to `name`, if it is close enough to be a plausible typo
/// (at most a third of the name's length in edits, and at least one edit allowed).
std::optional<std::string> nearest_name(const std::string& name,
                                        const std::vector<std::string>& candidates);

}  // namespace lidarpr::config
