#pragma once
/// \file
/// Random unit descriptors for the map and recognizer tests and benchmarks.

#include <cmath>
#include <cstddef>
#include <vector>

#include "core/rng.h"

namespace lidarpr::testing {

/// A vector of `dimension` standard normal draws from `rng`, L2-normalised (the norm summed
/// in double), as a descriptor of the mean+std head is.
inline std::vector<float> random_unit_vector(Rng& rng, std::size_t dimension) {
  std::vector<float> v(dimension);
  double norm = 0;
  for (auto& x : v) {
    x = static_cast<float>(rng.normal());
    norm += x * x;
  }
  for (auto& x : v) x = static_cast<float>(x / std::sqrt(norm));
  return v;
}

}  // namespace lidarpr::testing
