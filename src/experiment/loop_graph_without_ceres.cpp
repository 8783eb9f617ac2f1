// A build without Ceres: the replay's pose graph is refused, naming the option.

#include "core/build_features.h"
#include "experiment/loop_graph.h"

namespace lidarpr::posegraph {
class PoseGraph {};  // never built here: the unique_ptr only needs a complete type to delete
}  // namespace lidarpr::posegraph

namespace lidarpr::experiment {
namespace {
[[noreturn]] void refuse() {
  build::fail_without("Ceres", "the pose graph of `lidarpr loop --optimize` (pose_graph.optimize)",
                      "replay without --optimize");
}
}  // namespace

LoopGraph::LoopGraph(const posegraph::PoseGraphSettings& settings) : settings_(settings) {
  refuse();
}
LoopGraph::~LoopGraph() = default;
void LoopGraph::add_scan(const Eigen::Isometry3d&) {
  refuse();
}
std::size_t LoopGraph::size() const {
  refuse();
}
LoopGraphOptimization LoopGraph::add_closure(std::int64_t, std::int64_t, const Eigen::Isometry3d&,
                                             double, bool) {
  refuse();
}
std::vector<Eigen::Isometry3d> LoopGraph::poses() const {
  refuse();
}
std::vector<double> LoopGraph::closure_errors() const {
  refuse();
}
void LoopGraph::save(const std::filesystem::path&) const {
  refuse();
}
Eigen::Isometry3d LoopGraph::predict(const Eigen::Isometry3d&) const {
  refuse();
}
void LoopGraph::add_prior(const std::vector<std::optional<Eigen::Isometry3d>>&) {
  refuse();
}
bool LoopGraph::can_close_with(std::int64_t) const {
  refuse();
}
Eigen::Isometry3d LoopGraph::T_graph_odometry() const {
  refuse();
}
void LoopGraph::rebase(const Eigen::Isometry3d&) {
  refuse();
}
std::vector<Eigen::Isometry3d> LoopGraph::scan_poses() const {
  refuse();
}
}  // namespace lidarpr::experiment
