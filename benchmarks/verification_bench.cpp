// Geometric verification of the 17 real KITTI 00 loop pairs of ../shared (docs/benchmarks.md,
// section loop), one thread, 0.5 m voxels, the default VerificationConfig:
// - BM_VerificationCloud: a raw HDL-64E scan (about 122k points) to its voxel cloud;
// - BM_PrepareNormals: the plane normals of one voxel cloud (fast_gicp: once per place);
// - BM_Verify/<method>: one verification (registration and scoring) of a pair from the
//   official KITTI poses' relative pose, the pairs in turn; fast_gicp on prepared clouds,
//   PCL's gicp and icp as the recognizer calls them. Counters: accepted pairs and the
//   largest horizontal / yaw error against the pairs' reference pose (of the last round);
// - BM_VerifyFromOffGuess: fast_gicp from the reference moved 1.5 m, 0.5 m and 5 deg;
// - BM_VerifyFromScanContextYaw: fast_gicp from Scan Context's yaw alone (no translation):
//   the start of a revisit without a usable pose estimate (issue 31).
//   build/benchmarks/verification_bench
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <string>
#include <vector>

#include "core/build_features.h"
#include "data/poses.h"
#include "recognition/geometric_verification.h"
#include "scancontext/scan_context.h"
#include "support/kitti_loop_pairs.h"
#include "support/test_support.h"

namespace {

namespace rec = lidarpr::recognition;

struct Pair {
  lidarpr::data::Scan raw;
  rec::VerificationCloud query, candidate;
  /// Where the official KITTI poses put the two scans [m].
  Eigen::Vector3d query_position = Eigen::Vector3d::Zero();
  Eigen::Vector3d candidate_position = Eigen::Vector3d::Zero();
  Eigen::Isometry3d reference, from_official_poses;
  double scan_context_yaw_deg = 0;  ///< relative_yaw_deg of the raw scans' alignment
};

rec::VerificationConfig config_for(rec::VerificationMethod method) {
  rec::VerificationConfig config;
  config.method = method;
  return config;
}

const std::vector<Pair>& pairs() {
  static const std::vector<Pair> all = [] {
    std::vector<Pair> out;
    const auto shared = lidarpr::testing::shared_dir();
    if (!shared) return out;
    const auto config = config_for(rec::VerificationMethod::kFastGicp);
    const auto root = *shared / "data/kitti";
    const auto poses = lidarpr::data::read_kitti_poses(root / "poses/00.txt");
    const auto Tr = lidarpr::data::read_kitti_calib_tr(root / "sequences/00/calib.txt");
    const auto position = [&](const std::string& frame) -> Eigen::Vector3d {
      const Eigen::Matrix4d pose =
          lidarpr::data::kitti_velodyne_pose(poses.at(std::stoul(frame)), Tr).matrix();
      return pose.block<3, 1>(0, 3);
    };
    for (auto& p : lidarpr::testing::read_kitti_loop_pairs(*shared)) {
      Pair pair;
      pair.query_position = position(p.query_frame);
      pair.candidate_position = position(p.candidate_frame);
      pair.query = rec::verification_cloud(p.query, config.voxel_size_m);
      pair.candidate = rec::verification_cloud(p.candidate, config.voxel_size_m);
      rec::prepare_for_registration(pair.query, config);
      rec::prepare_for_registration(pair.candidate, config);
      const lidarpr::scancontext::ScanContextConfig sc;
      pair.scan_context_yaw_deg = lidarpr::scancontext::relative_yaw_deg(
          lidarpr::scancontext::distance(lidarpr::scancontext::make_scan_context(p.query, sc),
                                         lidarpr::scancontext::make_scan_context(p.candidate, sc),
                                         sc),
          sc);
      pair.raw = std::move(p.query);
      pair.reference = p.reference;
      pair.from_official_poses = p.from_official_poses;
      out.push_back(std::move(pair));
    }
    return out;
  }();
  return all;
}

bool have_pairs(benchmark::State& state) {
  if (pairs().empty()) state.SkipWithError("../shared not found (LIDARPR_SHARED_DIR)");
  return !pairs().empty();
}

void BM_VerificationCloud(benchmark::State& state) {
  if (!have_pairs(state)) return;
  std::size_t i = 0, points = 0;
  for (auto _ : state) {
    const auto cloud = rec::verification_cloud(pairs()[i % pairs().size()].raw, 0.5);
    points = cloud.size();
    benchmark::DoNotOptimize(cloud.xyz.data());
    ++i;
  }
  state.counters["voxel_points"] = static_cast<double>(points);
}
BENCHMARK(BM_VerificationCloud)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PrepareNormals(benchmark::State& state) {
  if (!have_pairs(state)) return;
  const auto config = config_for(rec::VerificationMethod::kFastGicp);
  std::size_t i = 0;
  for (auto _ : state) {
    rec::VerificationCloud cloud;
    cloud.xyz = pairs()[i % pairs().size()].query.xyz;
    rec::prepare_for_registration(cloud, config);
    benchmark::DoNotOptimize(cloud.normals.data());
    ++i;
  }
}
BENCHMARK(BM_PrepareNormals)->Unit(benchmark::kMillisecond)->UseRealTime();

enum class Start { kOfficialPoses, kOffGuess, kScanContextYaw };

void verify_pairs(benchmark::State& state, rec::VerificationMethod method, Start from) {
  if (!have_pairs(state)) return;
  if (method != rec::VerificationMethod::kFastGicp && !lidarpr::build::kWithPcl) {
    state.SkipWithError("built without PCL");
    return;
  }
  const auto config = config_for(method);
  std::vector<rec::VerificationResult> last(pairs().size());
  std::size_t i = 0, iterations = 0;
  for (auto _ : state) {
    const Pair& pair = pairs()[i % pairs().size()];
    Eigen::Isometry3d guess = pair.from_official_poses;
    if (from == Start::kOffGuess) {
      guess = pair.reference;
      guess.pretranslate(Eigen::Vector3d(1.5, 0.5, 0.0));
      guess.prerotate(Eigen::AngleAxisd(5.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
    } else if (from == Start::kScanContextYaw) {
      guess = Eigen::Isometry3d::Identity();
      guess.linear() =
          Eigen::AngleAxisd(pair.scan_context_yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ())
              .toRotationMatrix();
    }
    last[i % pairs().size()] = rec::verify(pair.query, pair.candidate, guess, config);
    iterations += static_cast<std::size_t>(last[i % pairs().size()].iterations);
    ++i;
  }
  double accepted = 0, worst_m = 0, worst_deg = 0;
  for (std::size_t k = 0; k < pairs().size(); ++k) {
    const auto error =
        lidarpr::testing::planar_error(last[k].T_candidate_query, pairs()[k].reference);
    accepted += last[k].accepted ? 1 : 0;
    worst_m = std::max(worst_m, error.translation_m);
    worst_deg = std::max(worst_deg, error.yaw_deg);
  }
  state.counters["accepted"] = accepted;
  state.counters["max_err_m"] = worst_m;
  state.counters["max_err_deg"] = worst_deg;
  state.counters["iterations"] = static_cast<double>(iterations) / static_cast<double>(i);
}

void BM_Verify(benchmark::State& state) {
  const auto method = static_cast<rec::VerificationMethod>(state.range(0));
  verify_pairs(state, method, Start::kOfficialPoses);
  state.SetLabel(method == rec::VerificationMethod::kFastGicp ? "fast_gicp"
                 : method == rec::VerificationMethod::kGicp   ? "PCL gicp"
                                                              : "PCL icp");
}
BENCHMARK(BM_Verify)
    ->Arg(static_cast<int>(rec::VerificationMethod::kFastGicp))
    ->Arg(static_cast<int>(rec::VerificationMethod::kGicp))
    ->Arg(static_cast<int>(rec::VerificationMethod::kIcp))
    ->Iterations(34)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_VerifyFromOffGuess(benchmark::State& state) {
  verify_pairs(state, rec::VerificationMethod::kFastGicp, Start::kOffGuess);
}
BENCHMARK(BM_VerifyFromOffGuess)->Iterations(34)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_VerifyFromScanContextYaw(benchmark::State& state) {
  verify_pairs(state, rec::VerificationMethod::kFastGicp, Start::kScanContextYaw);
}
BENCHMARK(BM_VerifyFromScanContextYaw)
    ->Iterations(17)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// The basin of fast_gicp: every pair from its reference moved by one offset (state.range(0)
/// picks it), counted as landed within 0.3 m / 1 deg of the reference; state.range(1) picks
/// the coarse-to-fine levels (loop.policy.verification.coarse_voxels_m).
struct BasinOffset {
  double x_m, y_m, yaw_deg;
};
const BasinOffset kBasinOffsets[] = {
    {1.5, 0.5, 5.0}, {3.0, 1.0, 15.0}, {5.0, 0.0, 30.0}, {-3.0, -1.0, -15.0}, {0.0, -5.0, -30.0}};
const std::vector<double> kCoarseLevels[] = {{}, {2.0, 1.0}, {4.0, 2.0, 1.0}};

void BM_VerifyBasin(benchmark::State& state) {
  if (!have_pairs(state)) return;
  const auto offset = kBasinOffsets[state.range(0)];
  auto config = config_for(rec::VerificationMethod::kFastGicp);
  config.coarse_voxels_m = kCoarseLevels[state.range(1)];
  std::vector<rec::VerificationResult> last(pairs().size());
  std::size_t i = 0;
  for (auto _ : state) {
    const Pair& pair = pairs()[i % pairs().size()];
    Eigen::Isometry3d guess = pair.reference;
    guess.pretranslate(Eigen::Vector3d(offset.x_m, offset.y_m, 0.0));
    guess.prerotate(Eigen::AngleAxisd(offset.yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
    last[i % pairs().size()] = rec::verify(pair.query, pair.candidate, guess, config);
    ++i;
  }
  double landed = 0, accepted = 0;
  for (std::size_t k = 0; k < pairs().size(); ++k) {
    const auto error =
        lidarpr::testing::planar_error(last[k].T_candidate_query, pairs()[k].reference);
    landed += error.translation_m <= 0.3 && error.yaw_deg <= 1.0 ? 1 : 0;
    accepted += last[k].accepted ? 1 : 0;
  }
  state.counters["landed"] = landed;
  state.counters["accepted"] = accepted;
  state.SetLabel(fmt::format("from {} m, {} m, {} deg off, coarse levels [{}]", offset.x_m,
                             offset.y_m, offset.yaw_deg, fmt::join(config.coarse_voxels_m, ", ")));
}
BENCHMARK(BM_VerifyBasin)
    ->ArgsProduct({{0, 1, 2, 3, 4}, {0, 1, 2}})
    ->Iterations(17)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// Wrong places: the query of each pair against the candidate of the next pair lying over
/// 50 m from it, from the identity (pose estimates that put the two at one place: what a
/// false descriptor match inside the radius gate hands the verification). Counters: the
/// wrong pairs accepted, their largest overlap and smallest fitness, beside the true pairs'
/// smallest overlap and largest fitness from the official poses' guess.
void BM_VerifyWrongPlace(benchmark::State& state) {
  if (!have_pairs(state)) return;
  auto config = config_for(rec::VerificationMethod::kFastGicp);
  config.coarse_voxels_m = kCoarseLevels[state.range(0)];
  const std::size_t n = pairs().size();
  std::vector<std::size_t> wrong(n);
  for (std::size_t k = 0; k < n; ++k) {
    std::size_t j = (k + 1) % n;
    while ((pairs()[j].candidate_position - pairs()[k].query_position).norm() < 50.0) {
      j = (j + 1) % n;
    }
    wrong[k] = j;
  }
  std::vector<rec::VerificationResult> last(n);
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i % n;
    last[k] = rec::verify(pairs()[k].query, pairs()[wrong[k]].candidate,
                          Eigen::Isometry3d::Identity(), config);
    ++i;
  }
  double accepted = 0, max_overlap = 0, min_fitness = 1e9;
  for (const auto& result : last) {
    accepted += result.accepted ? 1 : 0;
    max_overlap = std::max(max_overlap, result.overlap);
    min_fitness = std::min(min_fitness, result.fitness);
  }
  double true_min_overlap = 1, true_max_fitness = 0;
  for (const auto& pair : pairs()) {
    const auto result = rec::verify(pair.query, pair.candidate, pair.from_official_poses, config);
    true_min_overlap = std::min(true_min_overlap, result.overlap);
    true_max_fitness = std::max(true_max_fitness, result.fitness);
  }
  state.counters["wrong_accepted"] = accepted;
  state.counters["wrong_max_overlap"] = max_overlap;
  state.counters["wrong_min_fitness"] = min_fitness;
  state.counters["true_min_overlap"] = true_min_overlap;
  state.counters["true_max_fitness"] = true_max_fitness;
  state.SetLabel(fmt::format("coarse levels [{}]", fmt::join(config.coarse_voxels_m, ", ")));
}
BENCHMARK(BM_VerifyWrongPlace)
    ->DenseRange(0, 2)
    ->Iterations(17)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
