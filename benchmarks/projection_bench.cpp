// Preprocessing, the four projections and the projection-tensor cache on the real KITTI
// sample (../shared/data/kitti/sequences/00/velodyne, 34 HDL-64E scans), one thread
// unless named otherwise. Figures: docs/benchmarks.md (section projection).
//
//   build-*/benchmarks/projection_bench [--benchmark_filter=...]
// Environment: LIDARPR_SHARED_DIR (default <source>/../shared).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nanoflann.hpp>
#include <string>
#include <vector>

#include "core/memory.h"
#include "core/rng.h"
#include "data/scan_readers.h"
#include "data/sensor_model.h"
#include "projection/cache_builder.h"
#include "projection/curvature.h"
#include "projection/nearest_neighbours.h"
#include "projection/pipeline.h"
#include "projection/preprocess.h"

namespace {

namespace pr = lidarpr::projection;
namespace fs = std::filesystem;

fs::path kitti_folder() {
  const char* env = std::getenv("LIDARPR_SHARED_DIR");
  const fs::path shared =
      env ? fs::path(env) : fs::path(LIDARPR_SOURCE_DIR).parent_path() / "shared";
  return shared / "data/kitti/sequences/00/velodyne";
}

std::vector<fs::path> kitti_files() {
  std::vector<fs::path> files;
  if (!fs::exists(kitti_folder())) return files;
  for (const auto& entry : fs::directory_iterator(kitti_folder())) {
    if (entry.path().extension() == ".bin") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

const std::vector<lidarpr::data::Scan>& scans() {
  static const std::vector<lidarpr::data::Scan> loaded = [] {
    std::vector<lidarpr::data::Scan> out;
    for (const auto& file : kitti_files()) out.push_back(lidarpr::data::read_kitti_scan(file));
    return out;
  }();
  return loaded;
}

const lidarpr::data::SensorModel& sensor() {
  static const auto model = lidarpr::data::sensor_model_preset("hdl64e");
  return model;
}

const std::vector<pr::ProcessedScan>& processed();

/// Loads and preprocesses the sample outside any timed region.
bool have_scans(benchmark::State& state) {
  if (scans().empty()) {
    state.SkipWithError("KITTI sample not found (set LIDARPR_SHARED_DIR)");
    return false;
  }
  processed();
  return true;
}

pr::PreprocessConfig preprocess_config(pr::CurvatureMethod method) {
  pr::PreprocessConfig config;
  config.curvature.method = method;
  return config;
}

const std::vector<pr::ProcessedScan>& processed() {
  static const std::vector<pr::ProcessedScan> out = [] {
    std::vector<pr::ProcessedScan> v;
    for (const auto& scan : scans())
      v.push_back(pr::preprocess(scan, pr::PreprocessConfig{}, sensor()));
    return v;
  }();
  return out;
}

void BM_ReadKittiScan(benchmark::State& state) {
  const auto files = kitti_files();
  if (files.empty()) return state.SkipWithError("KITTI sample not found");
  std::size_t i = 0, points = 0;
  for (auto _ : state) {
    auto scan = lidarpr::data::read_kitti_scan(files[i++ % files.size()]);
    points += scan.size();
    benchmark::DoNotOptimize(scan);
  }
  state.counters["points"] = static_cast<double>(points) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_ReadKittiScan)->Unit(benchmark::kMillisecond);

void BM_SelectPoints(benchmark::State& state) {
  if (!have_scans(state)) return;
  const pr::PreprocessConfig config;
  std::size_t i = 0;
  for (auto _ : state) {
    auto out = pr::select_points(scans()[i++ % scans().size()], config, sensor());
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_SelectPoints)->Unit(benchmark::kMillisecond);

void BM_CurvatureFast(benchmark::State& state) {
  if (!have_scans(state)) return;
  const pr::CurvatureConfig config;
  std::size_t i = 0, points = 0;
  for (auto _ : state) {
    const auto& scan = processed()[i++ % processed().size()];
    auto kappa = pr::curvature_fast(scan.points, scan.beam_row, scan.beam_rows, config,
                                    sensor().azimuth_samples, &scan.azimuth);
    points += scan.size();
    benchmark::DoNotOptimize(kappa);
  }
  state.counters["points"] = static_cast<double>(points) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_CurvatureFast)->Unit(benchmark::kMillisecond);

void BM_CurvatureExact(benchmark::State& state) {
  if (!have_scans(state)) return;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& scan = processed()[i++ % processed().size()];
    auto kappa = pr::curvature_exact(scan.points, 30);
    benchmark::DoNotOptimize(kappa);
  }
}
BENCHMARK(BM_CurvatureExact)->Unit(benchmark::kMillisecond);

/// The exact path as it was up to aab276a, the reference of docs/benchmarks.md's figure:
/// one nanoflann K-NN query per point (leaf size 16), then the same covariance.
struct PointsAdaptor {
  const std::vector<lidarpr::data::Point>& points;
  std::size_t kdtree_get_point_count() const { return points.size(); }
  float kdtree_get_pt(std::size_t i, std::size_t dim) const {
    const auto& p = points[i];
    return dim == 0 ? p.x : (dim == 1 ? p.y : p.z);
  }
  template <class Box>
  bool kdtree_get_bbox(Box& /*box*/) const {
    return false;
  }
};

void BM_CurvatureExactNanoflann(benchmark::State& state) {
  if (!have_scans(state)) return;
  using Tree =
      nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PointsAdaptor>,
                                          PointsAdaptor, 3, std::uint32_t>;
  constexpr std::size_t k = 30;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& points = processed()[i++ % processed().size()].points;
    const PointsAdaptor adaptor{points};
    Tree tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    std::vector<std::uint32_t> index(k);
    std::vector<float> dist(k);
    std::vector<lidarpr::data::Point> neighbourhood(k);
    std::vector<float> kappa(points.size());
    for (std::size_t p = 0; p < points.size(); ++p) {
      const float query[3] = {points[p].x, points[p].y, points[p].z};
      const std::size_t found = tree.knnSearch(query, k, index.data(), dist.data());
      for (std::size_t j = 0; j < found; ++j) neighbourhood[j] = points[index[j]];
      kappa[p] = static_cast<float>(pr::covariance_curvature(neighbourhood));
    }
    benchmark::DoNotOptimize(kappa);
  }
}
BENCHMARK(BM_CurvatureExactNanoflann)->Unit(benchmark::kMillisecond);

/// The exact path's k = 30 neighbourhoods alone (the tree and the search, no covariance).
void BM_KNearestAll(benchmark::State& state) {
  if (!have_scans(state)) return;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& scan = processed()[i++ % processed().size()];
    std::size_t checksum = 0;
    pr::for_each_k_nearest(scan.points, 30,
                           [&](std::size_t point, const pr::Neighbourhood& neighbours) {
                             checksum += point + neighbours.index[0];
                           });
    benchmark::DoNotOptimize(checksum);
  }
}
BENCHMARK(BM_KNearestAll)->Unit(benchmark::kMillisecond);

void BM_Project(benchmark::State& state) {
  if (!have_scans(state)) return;
  const auto kind = pr::kAllProjections[static_cast<std::size_t>(state.range(0))];
  const pr::Projector projector(kind, pr::ProjectionConfig{}, sensor());
  state.SetLabel(pr::projection_name(kind));
  std::size_t i = 0;
  for (auto _ : state) {
    auto image = projector.project(processed()[i++ % processed().size()]);
    benchmark::DoNotOptimize(image);
  }
}
BENCHMARK(BM_Project)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

/// Preprocessing (ROI, curvature) + all four projections, from a scan in memory.
void BM_EndToEnd(benchmark::State& state) {
  if (!have_scans(state)) return;
  const auto method =
      state.range(0) == 0 ? pr::CurvatureMethod::kFast : pr::CurvatureMethod::kExact;
  state.SetLabel(method == pr::CurvatureMethod::kFast ? "fast curvature" : "exact curvature");
  const pr::ScanProjector pipeline(preprocess_config(method), pr::ProjectionConfig{}, sensor());
  std::size_t i = 0;
  for (auto _ : state) {
    auto images = pipeline.project(scans()[i++ % scans().size()]);
    benchmark::DoNotOptimize(images);
  }
}
BENCHMARK(BM_EndToEnd)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

/// Rotation augmentation: re-projecting a preprocessed scan under a random yaw.
void BM_ProjectRotated(benchmark::State& state) {
  if (!have_scans(state)) return;
  const pr::ScanProjector pipeline(pr::PreprocessConfig{}, pr::ProjectionConfig{}, sensor());
  lidarpr::Rng rng(1024);
  std::size_t i = 0;
  for (auto _ : state) {
    auto images = pipeline.project(processed()[i++ % processed().size()], rng.uniform(0, 2 * M_PI));
    benchmark::DoNotOptimize(images);
  }
}
BENCHMARK(BM_ProjectRotated)->Unit(benchmark::kMillisecond);

/// A cache of the KITTI sample, built once (both cores) in a temporary folder.
struct BuiltCache {
  fs::path root;
  pr::FrameSource source;
  pr::CacheSettings settings;
  pr::CacheBuildReport report;

  BuiltCache() {
    root = fs::temp_directory_path() / ("lidarpr-projection-bench-" + std::to_string(::getpid()));
    fs::remove_all(root);
    const auto files = kitti_files();
    source.sequence_id = "kitti-00-sample";
    source.dataset_identity = "bench";
    source.sensor = sensor();
    for (const auto& f : files) source.frame_ids.push_back(f.stem().string());
    source.load_scan = [files](std::size_t i) { return lidarpr::data::read_kitti_scan(files[i]); };
    settings.cache.root = root.string();
    settings.cache.threads = 2;
    report = pr::build_cache(source, settings);
  }
  ~BuiltCache() { fs::remove_all(root); }
};

BuiltCache& built_cache() {
  static BuiltCache cache;
  return cache;
}

/// Full cache build (load + preprocess + 4 projections + write) of the sample on 2 threads.
void BM_CacheBuild2Threads(benchmark::State& state) {
  if (!have_scans(state)) return;
  double frames = 0, seconds = 0;
  for (auto _ : state) {
    state.PauseTiming();
    fs::remove_all(built_cache().root);
    state.ResumeTiming();
    const auto report = pr::build_cache(built_cache().source, built_cache().settings);
    frames += static_cast<double>(report.computed);
    seconds += report.seconds;
  }
  state.counters["scans_per_s"] = frames / seconds;
}
BENCHMARK(BM_CacheBuild2Threads)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

void BM_CacheRead(benchmark::State& state) {
  if (!have_scans(state)) return;
  const auto kind = pr::kAllProjections[static_cast<std::size_t>(state.range(0))];
  const auto cache = pr::open_cache(built_cache().source, built_cache().settings, kind);
  std::vector<float> out(cache.values_per_frame());
  state.SetLabel(pr::projection_name(kind) + " float16 -> float32");
  std::size_t i = 0;
  for (auto _ : state) {
    cache.read(i++ % cache.size(), out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(out.size() * sizeof(float)));
}
BENCHMARK(BM_CacheRead)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);

}  // namespace

// As the lidarpr program does: freed per-scan buffers stay in the process (core/memory.h).
int main(int argc, char** argv) {
  lidarpr::retain_freed_memory();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
