#pragma once
/// \file
/// Deterministic input mutations for the fuzz harness: byte and bit changes, insertions,
/// deletions, truncation, splices of another input, interesting integers written over
/// binary fields and, for text formats, numbers replaced by hostile ones ("-1", 2^64,
/// 1e400, nan) and brackets repeated. The same Rng state gives the same mutant.

#include <string>
#include <vector>

#include "core/rng.h"

namespace lidarpr::fuzz {

/// One to four mutations of `input`; `pool` (other inputs of the target) feeds splices.
std::string mutate(const std::string& input, const std::vector<std::string>& pool, bool text,
                   Rng& rng);

}  // namespace lidarpr::fuzz
