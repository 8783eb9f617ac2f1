// The pose graph along the real KITTI 00 trajectory (../shared/data/trajectories): odometry
// drifting like a LiDAR odometry's (each step's length off by 1 % at random, 0.01 deg/m of
// yaw bias plus noise), closures at the revisits from the ground truth (5 cm, 0.2 deg of
// noise): one optimisation from the odometry as the graph grows to the size of KITTI 00
// (4,541 nodes), and one after a further closure from the optimum (what a robot pays per
// accepted closure). Figures: docs/benchmarks.md (section loop).
//
//   build/benchmarks/posegraph_bench
// Environment: LIDARPR_SHARED_DIR (default <source>/../shared).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include "core/rng.h"
#include "data/poses.h"
#include "eval/trajectory_error.h"
#include "posegraph/pose_graph.h"

namespace {

namespace pg = lidarpr::posegraph;
namespace fs = std::filesystem;

/// KITTI 00's ground truth in a body frame with z up (the camera's is y down, z forward).
const std::vector<Eigen::Isometry3d>& truth() {
  static const std::vector<Eigen::Isometry3d> poses = [] {
    const char* env = std::getenv("LIDARPR_SHARED_DIR");
    const fs::path shared =
        env ? fs::path(env) : fs::path(LIDARPR_SOURCE_DIR).parent_path() / "shared";
    const fs::path file = shared / "data/trajectories/kitti_00_poses.txt";
    std::vector<Eigen::Isometry3d> out;
    if (!fs::exists(file)) return out;
    Eigen::Isometry3d T_cam_body = Eigen::Isometry3d::Identity();
    T_cam_body.linear() << 0, -1, 0, 0, 0, -1, 1, 0, 0;  // body x, y, z = cam z, -x, -y
    for (const auto& T_w_cam : lidarpr::data::read_kitti_poses(file)) {
      out.push_back(T_cam_body.inverse() * T_w_cam * T_cam_body);
    }
    return out;
  }();
  return poses;
}

struct Problem {
  std::vector<Eigen::Isometry3d> odometry;
  std::vector<std::pair<std::size_t, std::size_t>> loops;
};

const Problem& problem() {
  static const Problem p = [] {
    Problem out;
    const auto& gt = truth();
    if (gt.empty()) return out;
    lidarpr::Rng rng(2024);
    out.odometry.push_back(gt[0]);
    for (std::size_t i = 1; i < gt.size(); ++i) {
      Eigen::Isometry3d step = gt[i - 1].inverse() * gt[i];
      const double length = step.translation().norm();
      step.translation() *= 1 + 0.01 * rng.normal();
      const double yaw = (0.01 + 0.005 * rng.normal()) * M_PI / 180 * length;
      step.linear() =
          Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * step.linear();
      Eigen::Isometry3d next = out.odometry.back() * step;
      // Thousands of products drift off orthonormal (KITTI's poses carry 1e-6 rounding).
      next.linear() = Eigen::Quaterniond(next.rotation()).normalized().toRotationMatrix();
      out.odometry.push_back(next);
    }
    // A revisit: the nearest earlier pose within 4 m that is at least 300 frames old; one
    // closure every 5th revisiting frame.
    std::size_t revisits = 0;
    for (std::size_t i = 300; i < gt.size(); ++i) {
      std::size_t best = gt.size();
      double best_d = 4.0;
      for (std::size_t j = 0; j + 300 <= i; ++j) {
        const double d = (gt[i].translation() - gt[j].translation()).norm();
        if (d < best_d) {
          best_d = d;
          best = j;
        }
      }
      if (best < gt.size() && revisits++ % 5 == 0) out.loops.emplace_back(best, i);
    }
    return out;
  }();
  return p;
}

pg::Matrix6d information(double sigma_t, double sigma_r_deg) {
  pg::Matrix6d m = pg::Matrix6d::Zero();
  const double sigma_r = sigma_r_deg * M_PI / 180;
  m.diagonal() << Eigen::Vector3d::Constant(1 / (sigma_t * sigma_t)),
      Eigen::Vector3d::Constant(1 / (sigma_r * sigma_r));
  return m;
}

/// The graph of the first `nodes` frames with the closures among them (all but the last
/// `held_back` of them).
pg::PoseGraph graph_of(std::size_t nodes, std::size_t held_back, std::size_t& loops) {
  const Problem& p = problem();
  pg::PoseGraph graph;
  for (std::size_t i = 0; i < nodes; ++i) graph.add_node(p.odometry[i]);
  const auto odometry_information = information(0.05, 0.2);
  for (std::size_t i = 1; i < nodes; ++i) {
    graph.add_odometry_edge(static_cast<std::int64_t>(i - 1), static_cast<std::int64_t>(i),
                            p.odometry[i - 1].inverse() * p.odometry[i], odometry_information);
  }
  std::vector<std::pair<std::size_t, std::size_t>> inside;
  for (const auto& loop : p.loops) {
    if (loop.second < nodes) inside.push_back(loop);
  }
  loops = inside.size() > held_back ? inside.size() - held_back : 0;
  lidarpr::Rng rng(7);
  for (std::size_t k = 0; k < loops; ++k) {
    const auto [a, b] = inside[k];
    Eigen::Isometry3d measured = truth()[a].inverse() * truth()[b];
    measured.translation() += 0.05 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
    measured.linear() = Eigen::AngleAxisd(0.2 * M_PI / 180 * rng.normal(), Eigen::Vector3d::UnitZ())
                            .toRotationMatrix() *
                        measured.linear();
    graph.add_loop_edge(static_cast<std::int64_t>(a), static_cast<std::int64_t>(b), measured,
                        information(0.1, 0.5));
  }
  return graph;
}

std::vector<Eigen::Isometry3d> first(std::size_t n) {
  return {truth().begin(), truth().begin() + static_cast<std::ptrdiff_t>(n)};
}

void BM_OptimizeFromOdometry(benchmark::State& state) {
  if (truth().empty()) return state.SkipWithError("../shared/data/trajectories not found");
  const auto nodes =
      std::min<std::size_t>(static_cast<std::size_t>(state.range(0)), truth().size());
  std::size_t loops = 0;
  pg::OptimizationReport report;
  double ate_before = 0, ate_after = 0, ate_aligned = 0;
  for (auto _ : state) {
    state.PauseTiming();
    pg::PoseGraph graph = graph_of(nodes, 0, loops);
    ate_before = lidarpr::eval::absolute_trajectory_error(graph.poses(), first(nodes), false);
    state.ResumeTiming();
    report = graph.optimize();
    state.PauseTiming();
    ate_after = lidarpr::eval::absolute_trajectory_error(graph.poses(), first(nodes), false);
    ate_aligned = lidarpr::eval::absolute_trajectory_error(graph.poses(), first(nodes), true);
    state.ResumeTiming();
  }
  state.counters["nodes"] = static_cast<double>(nodes);
  state.counters["loops"] = static_cast<double>(loops);
  state.counters["iterations"] = report.iterations;
  state.counters["ate_odometry_m"] = ate_before;
  state.counters["ate_optimised_m"] = ate_after;
  state.counters["ate_optimised_aligned_m"] = ate_aligned;
}
BENCHMARK(BM_OptimizeFromOdometry)
    ->Arg(500)
    ->Arg(1000)
    ->Arg(2000)
    ->Arg(4541)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// One closure more on a graph already at its optimum, optimised from there.
void BM_OptimizeAfterAClosure(benchmark::State& state) {
  if (truth().empty()) return state.SkipWithError("../shared/data/trajectories not found");
  const auto nodes =
      std::min<std::size_t>(static_cast<std::size_t>(state.range(0)), truth().size());
  std::size_t loops = 0;
  pg::OptimizationReport report;
  for (auto _ : state) {
    state.PauseTiming();
    pg::PoseGraph graph = graph_of(nodes, 1, loops);
    graph.optimize();
    std::size_t all = 0;
    const pg::PoseGraph full = graph_of(nodes, 0, all);
    const pg::Edge& last = full.edges().back();
    graph.add_loop_edge(last.from, last.to, last.T_from_to, last.information);
    state.ResumeTiming();
    report = graph.optimize();
  }
  state.counters["nodes"] = static_cast<double>(nodes);
  state.counters["iterations"] = report.iterations;
}
BENCHMARK(BM_OptimizeAfterAClosure)
    ->Arg(2000)
    ->Arg(4541)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
