// lidarpr.make_scan_context, scan_context_distance: the Scan Context baseline.

#include <pybind11/stl.h>

#include <memory>
#include <utility>

#include "arrays.h"
#include "bindings.h"
#include "core/error.h"
#include "scancontext/scan_context.h"

namespace lidarpr::python {

void bind_scan_context(py::module_& m) {
  using scancontext::ScanContext;
  py::class_<ScanContext, std::shared_ptr<ScanContext>>(
      m, "ScanContext",
      "A Scan Context descriptor (Kim & Kim 2018): the maximum height above the ground per "
      "(ring, sector) bin, equal to the original implementation's.")
      .def_readonly("rings", &ScanContext::rings)
      .def_readonly("sectors", &ScanContext::sectors)
      .def_property_readonly(
          "matrix",
          [](py::object self) {
            auto& c = self.cast<ScanContext&>();
            return read_only(py::array_t<float>({c.rings, c.sectors}, c.values.data(), self));
          },
          "(rings, sectors) float32 read-only view: max height [m] (+ lidar height) per bin, 0 empty.")
      .def(
          "ring_key",
          [](const ScanContext& c) {
            return to_numpy(scancontext::ring_key(c), {c.rings});
          },
          "(rings,) float32: the row means, the rotation-invariant key of the candidate search.")
      .def(
          "sector_key",
          [](const ScanContext& c) {
            return to_numpy(scancontext::sector_key(c), {c.sectors});
          },
          "(sectors,) float32: the column means, which give the coarse shift.");

  const auto settings = [](const py::object& config) {
    return config_or_defaults(config)->get().scan_context;
  };
  m.def(
      "make_scan_context",
      [settings](const py::array& points, const py::object& config) {
        const auto c = settings(config);
        scancontext::check_config(c);
        const data::Scan scan = scan_from_points(points);
        py::gil_scoped_release release;
        return std::make_shared<ScanContext>(scancontext::make_scan_context(scan, c));
      },
      py::arg("points"), py::arg("config") = py::none(),
      "points: (N, 4) or (N, 3) float32 [m] in the sensor frame. The config's scan_context "
      "section gives rings, sectors, max radius and lidar height (None: the original's "
      "20 x 60, 80 m, 2 m).");
  m.def(
      "scan_context_distance",
      [settings](const ScanContext& query, const ScanContext& candidate,
                 const py::object& config) {
        if (query.rings != candidate.rings || query.sectors != candidate.sectors) {
          fail("scan_context_distance: shapes differ ({} x {} and {} x {})", query.rings,
               query.sectors, candidate.rings, candidate.sectors);
        }
        const auto alignment = scancontext::distance(query, candidate, settings(config));
        return std::make_pair(alignment.distance, alignment.shift);
      },
      py::arg("query"), py::arg("candidate"), py::arg("config") = py::none(),
      "(distance, shift): the Scan Context distance in [0, 2] (0: the same place up to "
      "rotation) and the columns `candidate` is shifted by (yaw = shift * 360 / sectors "
      "degrees), searched as the original does (search_ratio of the config).");
}

}  // namespace lidarpr::python
