#pragma once
/// \file
/// numpy <-> C++ for the bindings: arrays are checked (dtype, shape, C order) before a
/// pointer is taken, so a wrong array is a lidarpr.Error naming the argument, never a
/// silent conversion or a crash; results hand their C++ buffer to numpy without a copy.

#include <nlohmann/json_fwd.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>

#include "data/scan.h"

namespace lidarpr::python {

namespace py = pybind11;

/// Throws lidarpr::Error unless `array` is of dtype T (an equivalent dtype object counts,
/// as after pickling; another byte order does not), of `ndim` dims and, when
/// `c_contiguous`, C-contiguous. `what` names the argument in the message ("points").
template <typename T>
void require_array(const py::array& array, int ndim, const std::string& what,
                   bool c_contiguous = true);

/// `object` as a numpy array, or lidarpr::Error naming `what` (a ragged list, a string).
py::array as_array(const py::handle& object, const std::string& what);

/// (N, 4, 4) float64 matrices of any memory layout (a view with other strides is read as
/// it is), row (i, r, c) as numpy indexes it; lidarpr::Error unless the shape is
/// (`rows`, 4, 4). For `rows` = 0 any N is taken.
std::vector<Eigen::Matrix4d> matrices_from(const py::array& array, std::size_t rows,
                                           const std::string& what);

/// A (4, 4) float64 T_world_sensor (None: no pose estimate) as an isometry, any memory
/// layout (a row of a bank's poses view too). A pose that is not a finite rigid transform is
/// refused here, naming `what` and the defect.
std::optional<Eigen::Isometry3d> pose_of(const py::object& pose, const std::string& what);

/// A pose as a (4, 4) float64 array.
py::array_t<double> matrix_of(const Eigen::Isometry3d& T);

/// (N, 4, 4) float64 poses as isometries, each a finite rigid transform (lidarpr::Error
/// naming `what`, the row and the defect otherwise).
std::vector<Eigen::Isometry3d> poses_of(const py::handle& poses, const std::string& what);

/// Poses as an (N, 4, 4) float64 array.
py::array_t<double> matrices_of(const std::vector<Eigen::Isometry3d>& poses);

/// A JSON value as the Python object json.loads makes of it: metrics.json's content and the
/// describer identity reach Python with the keys and values the files carry.
py::object from_json(const nlohmann::json& value);

/// Marks a view of C++ memory read-only: numpy must not write past the checks that made it.
py::array read_only(py::array array);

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
