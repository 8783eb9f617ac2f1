// lidarpr.PoseGraph: the SE(3) pose graph of loop closure (posegraph/pose_graph.h), in a
// build with Ceres.

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <string>
#include <vector>

#include "arrays.h"
#include "bindings.h"
#include "core/error.h"
#include "posegraph/pose_graph.h"

namespace lidarpr::python {
namespace {

using posegraph::LoopLoss;
using posegraph::Matrix6d;
using posegraph::PoseGraph;

Eigen::Isometry3d rigid(const py::object& T, const std::string& what) {
  if (T.is_none()) fail("{}: expected a (4, 4) float64 matrix, got None", what);
  return *pose_of(T, what);
}

Matrix6d information_of(const py::object& object) {
  const py::array array = as_array(object, "information");
  require_array<double>(array, 2, "information", /*c_contiguous=*/false);
  if (array.shape(0) != 6 || array.shape(1) != 6) {
    fail("information: expected a (6, 6) float64 matrix (translation, then rotation), got {}",
         shape_text(array));
  }
  const auto view = py::array_t<double>::ensure(array).unchecked<2>();
  Matrix6d m;
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) m(r, c) = view(r, c);
  }
  return m;
}

LoopLoss loss_of(const std::string& name) {
  if (name == "cauchy") return LoopLoss::kCauchy;
  if (name == "huber") return LoopLoss::kHuber;
  if (name == "none") return LoopLoss::kNone;
  fail("loop_loss '{}': expected one of cauchy, huber, none", name);
}

posegraph::PoseGraphConfig graph_config(const std::string& loop_loss, double loop_loss_scale,
                                        int max_iterations, double max_time_s) {
  posegraph::PoseGraphConfig config;
  config.loop_loss = loss_of(loop_loss);
  config.loop_loss_scale = loop_loss_scale;
  config.max_iterations = max_iterations;
  config.max_time_s = max_time_s;
  return config;
}

}  // namespace

void bind_posegraph(py::module_& m) {
  py::class_<PoseGraph>(
      m, "PoseGraph",
      "An SE(3) pose graph: nodes at T_world_node, odometry edges and loop edges (a robust "
      "loss on the loops), optimised with Ceres from the current estimates; the first node "
      "is held fixed, and any node added or marked fixed. Information matrices are (6, 6), translation then rotation.")
      .def(py::init([](const std::string& loop_loss, double loop_loss_scale, int max_iterations,
                       double max_time_s) {
             return PoseGraph(
                 graph_config(loop_loss, loop_loss_scale, max_iterations, max_time_s));
           }),
           py::arg("loop_loss") = "cauchy", py::arg("loop_loss_scale") = 3.0,
           py::arg("max_iterations") = 100, py::arg("max_time_s") = 0.0,
           "loop_loss: cauchy, huber or none; its scale in standard deviations of the "
           "whitened error; max_time_s 0: no budget.")
      .def(
          "add_node",
          [](PoseGraph& g, const py::object& T_world_node, bool fixed) {
            return g.add_node(rigid(T_world_node, "T_world_node"), fixed);
          },
          py::arg("T_world_node"), py::arg("fixed") = false,
          "Adds a node at its (4, 4) pose estimate (fixed: held there, e.g. a prior map's "
          "pose); returns its id.")
      .def("set_fixed", &PoseGraph::set_fixed, py::arg("node"), py::arg("fixed"),
           "Holds the node fixed or frees it (node 0 stays fixed: the gauge).")
      .def("fixed", &PoseGraph::fixed, py::arg("node"))
      .def(
          "transform_nodes",
          [](PoseGraph& g, std::int64_t first, const py::object& T) {
            g.transform_nodes(first, rigid(T, "T"));
          },
          py::arg("first"), py::arg("T"),
          "Moves nodes first .. N - 1 rigidly: T_world_node becomes T @ T_world_node.")
      .def(
          "add_odometry_edge",
          [](PoseGraph& g, std::int64_t from, std::int64_t to, const py::object& T_from_to,
             const py::object& information) {
            g.add_odometry_edge(from, to, rigid(T_from_to, "T_from_to"),
                                information_of(information));
          },
          py::arg("from_node"), py::arg("to_node"), py::arg("T_from_to"), py::arg("information"))
      .def(
          "add_loop_edge",
          [](PoseGraph& g, std::int64_t from, std::int64_t to, const py::object& T_from_to,
             const py::object& information) {
            g.add_loop_edge(from, to, rigid(T_from_to, "T_from_to"), information_of(information));
          },
          py::arg("from_node"), py::arg("to_node"), py::arg("T_from_to"), py::arg("information"))
      .def(
          "optimize",
          [](PoseGraph& g) {
            posegraph::OptimizationReport report;
            {
              py::gil_scoped_release release;
              report = g.optimize();
            }
            py::dict d;
            d["iterations"] = report.iterations;
            d["initial_cost"] = report.initial_cost;
            d["final_cost"] = report.final_cost;
            d["time_s"] = report.time_s;
            d["converged"] = report.converged;
            return d;
          },
          "Optimises every pose but the first; returns iterations, initial_cost, "
          "final_cost, time_s and converged.")
      .def("__len__", &PoseGraph::size)
      .def(
          "pose", [](const PoseGraph& g, std::int64_t id) { return matrix_of(g.pose(id)); },
          py::arg("node"), "(4, 4) float64: the node's current estimate.")
      .def(
          "poses", [](const PoseGraph& g) { return matrices_of(g.poses()); },
          "(N, 4, 4) float64: every node's current estimate.")
      .def(
          "loop_edge_errors",
          [](const PoseGraph& g) {
            std::vector<double> errors = g.loop_edge_errors();
            const auto n = static_cast<py::ssize_t>(errors.size());
            return to_numpy(std::move(errors), {n});
          },
          "(L,) float64: each loop edge's whitened error sqrt(e^T I e) at the current "
          "poses, in the order added (a false closure stands out by many standard deviations).")
      .def(
          "save", [](const PoseGraph& g, const std::filesystem::path& dir) { g.save(dir); },
          py::arg("dir"),
          "Writes nodes.npy (N, 7: x y z qx qy qz qw), edges.npy (E, 46: from, to, loop, "
          "the measurement's 7, the information's 36) and fixed.npy (N, uint8) into the folder.")
      .def_static(
          "load",
          [](const std::filesystem::path& dir, const std::string& loop_loss,
             double loop_loss_scale, int max_iterations, double max_time_s) {
            return PoseGraph::load(dir, graph_config(loop_loss, loop_loss_scale, max_iterations,
                                                     max_time_s));
          },
          py::arg("dir"), py::arg("loop_loss") = "cauchy", py::arg("loop_loss_scale") = 3.0,
          py::arg("max_iterations") = 100, py::arg("max_time_s") = 0.0,
          "The graph save() wrote, solved with these settings (those of the constructor).");
}

}  // namespace lidarpr::python
