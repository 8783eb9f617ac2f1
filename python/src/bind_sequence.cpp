// lidarpr.open_sequence: a dataset sequence of the config, scans read when asked for.

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "arrays.h"
#include "bindings.h"
#include "core/error.h"
#include "data/ground_truth.h"
#include "data/open_sequence.h"
#include "data/sequence.h"

namespace lidarpr::python {
namespace {

/// An open sequence and the revisit rule of the config it came from.
struct OpenSequence {
  std::unique_ptr<data::Sequence> sequence;
  data::RevisitCriteria ground_truth;
};

std::size_t checked_frame(const data::Sequence& sequence, py::ssize_t given) {
  const auto size = static_cast<py::ssize_t>(sequence.size());
  const py::ssize_t index = given < 0 ? given + size : given;
  if (index < 0 || index >= size) {
    throw py::index_error("frame " + std::to_string(given) + " of " + sequence.id() + " (" +
                          std::to_string(size) + " frames)");
  }
  return static_cast<std::size_t>(index);
}

py::array_t<double> poses_of(const data::Sequence& sequence) {
  const std::size_t n = sequence.size();
  std::vector<double> values(n * 16);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Matrix4d& m = sequence.frame(i).T_world_sensor.matrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) values[i * 16 + static_cast<std::size_t>(r * 4 + c)] = m(r, c);
    }
  }
  return to_numpy(std::move(values), {static_cast<py::ssize_t>(n), 4, 4});
}

}  // namespace

void bind_sequence(py::module_& m) {
  py::class_<OpenSequence, std::shared_ptr<OpenSequence>>(
      m, "Sequence",
      "A dataset sequence of a config (KITTI, NCLT, HeLiPR, generic) after frame selection: "
      "file list, times and poses are read when it is opened, scans when indexed.")
      .def_property_readonly(
          "id", [](const OpenSequence& s) { return s.sequence->id(); }, "'kitti/00', ...")
      .def("__len__", [](const OpenSequence& s) { return s.sequence->size(); })
      .def(
          "__getitem__",
          [](const OpenSequence& s, py::ssize_t index) {
            const std::size_t i = checked_frame(*s.sequence, index);
            data::Scan scan;
            {
              py::gil_scoped_release release;
              scan = s.sequence->load_scan(i);
            }
            return points_to_numpy(std::move(scan));
          },
          py::arg("index"), "The scan of frame `index`: (N, 4) float32 x, y, z [m], intensity.")
      .def_property_readonly(
          "poses", [](const OpenSequence& s) { return poses_of(*s.sequence); },
          "(N, 4, 4) float64 T_world_sensor [m] (identity when the sequence has no poses).")
      .def_property_readonly(
          "timestamps",
          [](const OpenSequence& s) {
            std::vector<double> t;
            for (const auto& f : s.sequence->frames()) t.push_back(f.timestamp_s);
            return to_numpy(std::move(t), {static_cast<py::ssize_t>(s.sequence->size())});
          },
          "(N,) float64 [s].")
      .def_property_readonly(
          "frame_ids",
          [](const OpenSequence& s) {
            std::vector<std::int64_t> ids;
            for (const auto& f : s.sequence->frames()) ids.push_back(f.frame_id);
            return to_numpy(std::move(ids), {static_cast<py::ssize_t>(s.sequence->size())});
          },
          "(N,) int64 frame ids (KITTI: the file number).")
      .def_property_readonly(
          "scan_paths",
          [](const OpenSequence& s) {
            std::vector<std::filesystem::path> paths;
            for (const auto& f : s.sequence->frames()) paths.push_back(f.scan_path);
            return paths;
          },
          "The scan file of each frame.")
      .def_property_readonly(
          "has_poses", [](const OpenSequence& s) { return s.sequence->has_poses(); },
          "False for sequences without ground truth (KITTI 11-21).")
      .def_property_readonly(
          "sensor", [](const OpenSequence& s) { return s.sequence->sensor().name; },
          "The beam table's name.")
      .def(
          "revisits",
          [](const OpenSequence& s) {
            s.sequence->require_poses("ground-truth revisits");
            const data::FrameSet frames = data::frame_set_of(*s.sequence);
            std::vector<std::vector<std::size_t>> positives;
            {
              py::gil_scoped_release release;
              positives = data::find_positives(frames, frames, s.ground_truth, true);
            }
            py::list out;
            for (auto& list : positives) {
              std::vector<std::int64_t> rows(list.begin(), list.end());
              const auto n = static_cast<py::ssize_t>(rows.size());
              out.append(to_numpy(std::move(rows), {n}));
            }
            return out;
          },
          "Ground-truth revisits within the sequence under dataset.ground_truth (distance, "
          "planar, frames and seconds excluded): one int64 array of frame indices per frame.");

  m.def(
      "open_sequence",
      [](const py::object& config, const std::string& name) {
        const auto held = config_or_defaults(config);  // keeps the config alive below
        const ExperimentConfig& c = held->get();
        return std::make_shared<OpenSequence>(
            OpenSequence{data::open_sequence(c.dataset, name), c.dataset.ground_truth});
      },
      py::arg("config"), py::arg("name"),
      "Opens sequence `name` (e.g. '00', '2012-01-15') of the config's dataset section. "
      "Raises lidarpr.Error naming the folder, file or line that is missing or malformed.");
}

}  // namespace lidarpr::python
