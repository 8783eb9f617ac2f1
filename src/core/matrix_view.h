#pragma once
/// \file
/// A read-only view of a row-major float matrix: descriptor banks as the trainer's mining,
/// its validation and the evaluator's retrieval read them, without owning or copying.

#include <cstddef>

namespace lidarpr {

/// Row i, component j is data[i * dim + j]; the memory belongs to someone else.
struct MatrixView {
  const float* data = nullptr;
  std::size_t rows = 0;
  std::size_t dim = 0;

  const float* row(std::size_t i) const { return data + i * dim; }
};

}  // namespace lidarpr
