#pragma once
/// \file
/// How many worker threads a `threads` setting means: the keys `simulation.threads`,
/// `cache.threads` and `dataset stats --threads` share one rule.

#include <algorithm>
#include <thread>

namespace lidarpr {

/// `setting` when positive, else every hardware thread (at least one).
inline unsigned worker_count(int setting) {
  if (setting > 0) return static_cast<unsigned>(setting);
  return std::max(1u, std::thread::hardware_concurrency());
}

}  // namespace lidarpr
