#include "arrays.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstring>

#include "core/error.h"
#include "data/poses.h"

namespace lidarpr::python {

namespace {

template <typename T>
const char* dtype_name() {
  if constexpr (std::is_same_v<T, float>) return "float32";
  if constexpr (std::is_same_v<T, double>) return "float64";
  if constexpr (std::is_same_v<T, std::int64_t>) return "int64";
  return "?";
}

}  // namespace

std::string shape_text(const py::array& array) {
  std::string text = "(";
  for (py::ssize_t i = 0; i < array.ndim(); ++i) {
    text += (i > 0 ? ", " : "") + std::to_string(array.shape(i));
  }
  return text + (array.ndim() == 1 ? ",)" : ")");
}

template <typename T>
void require_array(const py::array& array, int ndim, const std::string& what,
                   bool c_contiguous) {
  if (!py::detail::npy_api::get().PyArray_EquivTypes_(array.dtype().ptr(),
                                                       py::dtype::of<T>().ptr())) {
    fail("{}: expected a {} array, got dtype {} (convert with .astype(numpy.{}))", what,
         dtype_name<T>(), std::string(py::str(array.dtype())), dtype_name<T>());
  }
  if (array.ndim() != ndim) {
    fail("{}: expected {} dimensions, got shape {}", what, ndim, shape_text(array));
  }
  if (c_contiguous && !(array.flags() & py::array::c_style)) {
    fail("{}: the array is not C-contiguous (a transposed or sliced view); pass "
         "numpy.ascontiguousarray({})", what, what);
  }
}

template void require_array<float>(const py::array&, int, const std::string&, bool);
template void require_array<double>(const py::array&, int, const std::string&, bool);
template void require_array<std::int64_t>(const py::array&, int, const std::string&, bool);

py::array as_array(const py::handle& object, const std::string& what) {
  if (py::isinstance<py::array>(object)) return py::reinterpret_borrow<py::array>(object);
  try {
    return py::module_::import("numpy").attr("asarray")(object).cast<py::array>();
  } catch (const py::error_already_set& error) {
    fail("{}: not an array ({})", what, error.what());
  }
}

std::vector<Eigen::Matrix4d> matrices_from(const py::array& array, std::size_t rows,
                                           const std::string& what) {
  require_array<double>(array, 3, what, /*c_contiguous=*/false);
  if ((rows > 0 && static_cast<std::size_t>(array.shape(0)) != rows) || array.shape(1) != 4 ||
      array.shape(2) != 4) {
    fail("{}: expected ({}, 4, 4) float64 matrices, got {}", what,
         rows > 0 ? std::to_string(rows) : std::string("N"), shape_text(array));
  }
  const auto typed = py::array_t<double>::ensure(array);
  const auto view = typed.unchecked<3>();
  std::vector<Eigen::Matrix4d> out(static_cast<std::size_t>(array.shape(0)));
  for (py::ssize_t i = 0; i < array.shape(0); ++i) {
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) out[static_cast<std::size_t>(i)](r, c) = view(i, r, c);
    }
  }
  return out;
}

std::optional<Eigen::Isometry3d> pose_of(const py::object& pose, const std::string& what) {
  if (pose.is_none()) return std::nullopt;
  py::array array = as_array(pose, what);
  if (array.ndim() != 2) {
    fail("{}: expected a (4, 4) float64 matrix, got shape {}", what, shape_text(array));
  }
  array = array.attr("reshape")(1, array.shape(0), array.shape(1)).cast<py::array>();
  const Eigen::Matrix4d matrix = matrices_from(array, 1, what).front();
  if (const std::string defect = data::rigid_defect(matrix); !defect.empty()) {
    fail("{}: not a rigid transform: {}", what, defect);
  }
  Eigen::Isometry3d T;
  T.matrix() = matrix;
  return T;
}

py::array_t<double> matrix_of(const Eigen::Isometry3d& T) {
  std::vector<double> values(16);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) values[static_cast<std::size_t>(r * 4 + c)] = T.matrix()(r, c);
  }
  return to_numpy(std::move(values), {4, 4});
}

std::vector<Eigen::Isometry3d> poses_of(const py::handle& poses, const std::string& what) {
  const std::vector<Eigen::Matrix4d> matrices = matrices_from(as_array(poses, what), 0, what);
  std::vector<Eigen::Isometry3d> out(matrices.size());
  for (std::size_t i = 0; i < matrices.size(); ++i) {
    if (const std::string defect = data::rigid_defect(matrices[i]); !defect.empty()) {
      fail("{}[{}]: not a rigid transform: {}", what, i, defect);
    }
    out[i].matrix() = matrices[i];
  }
  return out;
}

py::array_t<double> matrices_of(const std::vector<Eigen::Isometry3d>& poses) {
  std::vector<double> values;
  values.reserve(poses.size() * 16);
  for (const auto& T : poses) {
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) values.push_back(T.matrix()(r, c));
    }
  }
  return to_numpy(std::move(values), {static_cast<py::ssize_t>(poses.size()), 4, 4});
}

py::object from_json(const nlohmann::json& value) {
  return py::module_::import("json").attr("loads")(value.dump());
}

py::array read_only(py::array array) {
  py::detail::array_proxy(array.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return array;
}

data::Scan scan_from_points(const py::array& points, const std::string& what) {
  require_array<float>(points, 2, what);
  const auto rows = static_cast<std::size_t>(points.shape(0));
  const auto columns = points.shape(1);
  if (columns != 3 && columns != 4) {
    fail("{}: expected (N, 3) or (N, 4) columns x, y, z[, intensity], got shape {}", what,
         shape_text(points));
  }
  data::Scan scan;
  scan.points.resize(rows);
  const auto* values = static_cast<const float*>(points.data());
  if (rows == 0) return scan;
  if (columns == 4) {
    std::memcpy(static_cast<void*>(scan.points.data()), values, rows * sizeof(data::Point));
  } else {
    for (std::size_t i = 0; i < rows; ++i) {
      scan.points[i] = {values[3 * i], values[3 * i + 1], values[3 * i + 2], 0.0f};
    }
  }
  return scan;
}

py::array_t<float> points_to_numpy(data::Scan&& scan) {
  auto* owned = new std::vector<data::Point>(std::move(scan.points));
  py::capsule free_when_done(owned,
                             [](void* p) { delete static_cast<std::vector<data::Point>*>(p); });
  return py::array_t<float>({static_cast<py::ssize_t>(owned->size()), py::ssize_t{4}},
                            reinterpret_cast<float*>(owned->data()), free_when_done);
}

}  // namespace lidarpr::python
