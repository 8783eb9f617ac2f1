#pragma once
/// \file
/// numpy <-> C++ for the bindings: arrays are checked (dtype, shape, C order) before a
/// pointer is taken, so a wrong array is a lidarpr.Error naming the argument, never a
/// silent conversion or a crash; results hand their C++ buffer to numpy without a copy.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "data/scan.h"

namespace lidarpr::python {

namespace py = pybind11;

/// Throws lidarpr::Error unless `array` is C-contiguous, of dtype T and of `ndim` dims.
/// `what` names the argument in the message ("points").
template <typename T>
void require_array(const py::array& array, int ndim, const std::string& what);

/// The shape of a checked array as "(3, 4)".
std::string shape_text(const py::array& array);

/// An (N, 3) or (N, 4) float32 C-contiguous array (x, y, z[, intensity] in metres) as a
/// scan; intensity 0 for three columns. One copy into the scan's own points.
data::Scan scan_from_points(const py::array& points, const std::string& what = "points");

/// A numpy array that owns `values` (moved, not copied) with the given shape.
template <typename T>
py::array_t<T> to_numpy(std::vector<T>&& values, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<T>(std::move(values));
  py::capsule free_when_done(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(std::move(shape), owned->data(), free_when_done);
}

/// The (N, 4) float32 points of a scan (moved out of it).
py::array_t<float> points_to_numpy(data::Scan&& scan);

}  // namespace lidarpr::python
