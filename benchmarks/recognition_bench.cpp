// Online loop closure (docs/benchmarks.md, section loop):
// - BM_ProcessKittiScan/<preset>: PlaceRecognizer::process per scan, one thread, the 34
//   real KITTI 00 HDL-64E scans of ../shared streamed in time order (again and again, later
//   passes stamped after the earlier ones), read from disk each time; BEV 256 x 256 (the
//   paper's), fast curvature, NetVLAD 64 (k-means on 8 of the scans). Counters: p50 / p95 /
//   p99 / max of the end-to-end time and the mean of each stage [ms].
// - BM_MapQuery/<entries>/<index>: one query against a map of synthetic unit descriptors
//   (D = 256), every entry eligible (FAISS search) or only those within 10 m (exhaustive
//   over the gated set).
//
//   build/benchmarks/recognition_bench [--benchmark_filter=...]
// Environment: LIDARPR_SHARED_DIR (default ../shared), LIDARPR_BENCH_DIR (exported backbones).
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <string>

#include "bench_backbones.h"
#include "core/memory.h"
#include "core/rng.h"
#include "data/poses.h"
#include "data/scan_readers.h"
#include "data/sensor_model.h"
#include "model/compute_threads.h"
#include "model/model_config.h"
#include "recognition/model_scan_describer.h"
#include "recognition/place_recognizer.h"
#include "support/random_vectors.h"
#include "support/test_support.h"

namespace {

namespace rec = lidarpr::recognition;
namespace fs = std::filesystem;

struct KittiStream {
  std::vector<fs::path> scans;
  std::vector<Eigen::Isometry3d> poses;  // LiDAR poses of those scans
  std::vector<double> times;
};

/// The KITTI 00 sample of ../shared, with its poses (camera poses moved to the LiDAR by
/// the calibration) and times.
const KittiStream& kitti_stream() {
  static const KittiStream stream = [] {
    KittiStream out;
    const auto shared = lidarpr::testing::shared_dir();
    if (!shared) return out;
    const fs::path root = *shared / "data/kitti";
    const auto all_poses = lidarpr::data::read_kitti_poses(root / "poses/00.txt");
    const auto all_times = lidarpr::data::read_kitti_times(root / "sequences/00/times.txt");
    const auto Tr = lidarpr::data::read_kitti_calib_tr(root / "sequences/00/calib.txt");
    for (const auto& entry : fs::directory_iterator(root / "sequences/00/velodyne")) {
      out.scans.push_back(entry.path());
    }
    std::sort(out.scans.begin(), out.scans.end());
    for (const auto& scan : out.scans) {
      const auto frame = static_cast<std::size_t>(std::stoul(scan.stem().string()));
      out.poses.push_back(lidarpr::data::kitti_velodyne_pose(all_poses[frame], Tr));
      out.times.push_back(all_times[frame]);
    }
    return out;
  }();
  return stream;
}

double percentile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  const auto index = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size())));
  return values[std::min(values.size() - 1, index == 0 ? 0 : index - 1)];
}

/// state.range(0): model.precision (0 fp32, 1 bf16, 2 int8).
void process_kitti(benchmark::State& state, const std::string& preset) {
  const auto precision = static_cast<lidarpr::model::Precision>(state.range(0));
  const auto& stream = kitti_stream();
  if (stream.scans.empty()) {
    state.SkipWithError("../shared (KITTI 00 sample) not present");
    return;
  }
  lidarpr::retain_freed_memory();
  // One thread in every pool: torch::set_num_threads alone leaves OpenBLAS's at every core.
  lidarpr::model::set_compute_threads(1, precision);
  rec::ModelDescriberOptions options;
  options.preprocess.curvature.method = lidarpr::projection::CurvatureMethod::kFast;
  options.kind = lidarpr::projection::ProjectionKind::kBev;
  options.model.backbone = lidarpr::bench::backbone_file(preset);
  options.model.device = "cpu";
  options.model.precision = precision;
  options.model.head.netvlad.clusters = 64;
  options.sensor = lidarpr::data::sensor_model_preset("hdl64e");
  auto describer = std::make_unique<rec::ModelScanDescriber>(options);
  std::vector<lidarpr::data::Scan> init;
  for (std::size_t i = 0; i < 8; ++i)
    init.push_back(lidarpr::data::read_kitti_scan(stream.scans[i]));
  describer->initialize_head(init);
  rec::LoopPolicy policy;
  policy.threshold = 0.5;
  rec::PlaceRecognizer recognizer(std::move(describer), policy);

  std::vector<double> total, read, preprocess, project, describe, search;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i % stream.scans.size();
    const double pass = static_cast<double>(i / stream.scans.size());
    const auto start = std::chrono::steady_clock::now();
    const auto scan = lidarpr::data::read_kitti_scan(stream.scans[k]);
    const double read_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    const auto decision =
        recognizer.process(scan, stream.poses[k], stream.times[k] + 1000.0 * pass);
    benchmark::DoNotOptimize(decision.accepted);
    read.push_back(read_ms);
    preprocess.push_back(decision.times.preprocess_ms);
    project.push_back(decision.times.project_ms);
    describe.push_back(decision.times.describe_ms);
    search.push_back(decision.times.search_ms);
    total.push_back(read_ms + decision.times.total_ms());
    ++i;
  }
  const auto mean = [](const std::vector<double>& v) {
    double sum = 0;
    for (double x : v) sum += x;
    return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
  };
  state.counters["p50_ms"] = percentile(total, 0.50);
  state.counters["p95_ms"] = percentile(total, 0.95);
  state.counters["p99_ms"] = percentile(total, 0.99);
  state.counters["max_ms"] = *std::max_element(total.begin(), total.end());
  state.counters["read_ms"] = mean(read);
  state.counters["preprocess_ms"] = mean(preprocess);
  state.counters["project_ms"] = mean(project);
  state.counters["describe_ms"] = mean(describe);
  state.counters["search_ms"] = mean(search);
  state.SetLabel(fmt::format("{} {}, D {}, {} torch thread, {} OpenBLAS", preset,
                             lidarpr::model::precision_names().name(precision),
                             recognizer.describer().dimension, torch::get_num_threads(),
                             lidarpr::model::openblas_threads()));
}

void BM_ProcessKittiScanTiny(benchmark::State& state) {
  process_kitti(state, "tiny");
}
void BM_ProcessKittiScanVitS16(benchmark::State& state) {
  process_kitti(state, "vits16");
}
void BM_ProcessKittiScanVitB16(benchmark::State& state) {
  process_kitti(state, "vitb16");
}
BENCHMARK(BM_ProcessKittiScanTiny)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("precision")
    ->Iterations(340)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ProcessKittiScanVitS16)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("precision")
    ->Iterations(68)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ProcessKittiScanVitB16)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("precision")
    ->Iterations(34)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// Describes synthetic unit descriptors; the map is filled through add(descriptor).
class SyntheticDescriber : public rec::ScanDescriber {
 public:
  const rec::DescriberIdentity& identity() const override { return identity_; }
  std::vector<float> describe(const lidarpr::data::Scan&, rec::StageTimes*) override {
    return std::vector<float>(256, 0.0625f);
  }

 private:
  rec::DescriberIdentity identity_{"synthetic", 256, "", "", "", ""};
};

std::vector<float> unit_vector(lidarpr::Rng& rng) {
  return lidarpr::testing::random_unit_vector(rng, 256);
}

/// One map per (entries, index), kept: filling 100k entries of HNSW32 takes a while.
rec::PlaceRecognizer& map_of(std::int64_t entries, const std::string& factory) {
  static std::map<std::string, std::unique_ptr<rec::PlaceRecognizer>> maps;
  auto& slot = maps[fmt::format("{}/{}", entries, factory)];
  if (!slot) {
    rec::LoopPolicy policy;
    policy.exclude_recent_s = 30;
    policy.top_k = 5;
    slot = std::make_unique<rec::PlaceRecognizer>(std::make_unique<SyntheticDescriber>(), policy,
                                                  rec::MapIndexConfig{factory});
    lidarpr::Rng rng(7);
    for (std::int64_t i = 0; i < entries; ++i) {
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.translation().x() = static_cast<double>(i);  // one metre apart along x
      slot->add(unit_vector(rng), pose, 0.1 * static_cast<double>(i));
    }
  }
  return *slot;
}

void map_query(benchmark::State& state, const std::string& factory) {
  const std::int64_t entries = state.range(0);
  const bool gated = state.range(1) != 0;
  auto& recognizer = map_of(entries, factory);
  rec::LoopPolicy policy = recognizer.policy();
  policy.radius_gate = gated;
  lidarpr::Rng rng(11);
  Eigen::Isometry3d here = Eigen::Isometry3d::Identity();
  here.translation().x() = static_cast<double>(entries) / 2;
  const rec::QueryContext context{0.1 * static_cast<double>(entries) + 60.0, here};
  for (auto _ : state) {
    const auto candidates = recognizer.query(unit_vector(rng), context, policy);
    benchmark::DoNotOptimize(candidates.data());
  }
  state.SetLabel(fmt::format("{}, {}", factory, gated ? "radius gate 10 m" : "all eligible"));
}

void BM_MapQueryFlat(benchmark::State& state) {
  map_query(state, "Flat");
}
void BM_MapQueryHnsw(benchmark::State& state) {
  map_query(state, "HNSW32");
}
BENCHMARK(BM_MapQueryFlat)
    ->ArgsProduct({{1000, 10000, 100000}, {0, 1}})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK(BM_MapQueryHnsw)
    ->ArgsProduct({{1000, 10000, 100000}, {0, 1}})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
