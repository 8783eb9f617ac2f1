// The Scan Context baseline's speed (docs/benchmarks.md, section eval): one thread,
// the 34 real KITTI 00 HDL-64E scans of ../shared.
// - BM_ScanContextDescribe: the 20 x 60 matrix and its ring key, per scan;
// - BM_ScanContextQuery: one query against a 4,541-frame map (KITTI 00's size, matrices
//   of the real scans repeated): the 10 nearest ring keys (exact L2, as IndexFlatL2) and
//   the Scan Context distance to each, as the original's detectLoopClosureID does;
// - BM_ScanContextDistance: one distance (sector-key alignment, then 7 shifts).
//   build/benchmarks/scancontext_bench
#include <benchmark/benchmark.h>
#include <faiss/IndexFlat.h>

#include <algorithm>
#include <filesystem>
#include <vector>

#include "data/scan_readers.h"
#include "scancontext/scan_context.h"
#include "support/test_support.h"

namespace {

namespace sc = lidarpr::scancontext;

const std::vector<lidarpr::data::Scan>& scans() {
  static const std::vector<lidarpr::data::Scan> all = [] {
    std::vector<lidarpr::data::Scan> out;
    const auto shared = lidarpr::testing::shared_dir();
    if (!shared) return out;
    std::vector<std::filesystem::path> files;
    for (const auto& e :
         std::filesystem::directory_iterator(*shared / "data/kitti/sequences/00/velodyne")) {
      files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) out.push_back(lidarpr::data::read_kitti_scan(f));
    return out;
  }();
  return all;
}

void BM_ScanContextDescribe(benchmark::State& state) {
  if (scans().empty()) return state.SkipWithError("../shared (KITTI 00 sample) not present");
  const sc::ScanContextConfig config;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto context = sc::make_scan_context(scans()[i++ % scans().size()], config);
    benchmark::DoNotOptimize(sc::ring_key(context).data());
  }
}
BENCHMARK(BM_ScanContextDescribe)->Unit(benchmark::kMillisecond);

void BM_ScanContextDistance(benchmark::State& state) {
  if (scans().empty()) return state.SkipWithError("../shared (KITTI 00 sample) not present");
  const sc::ScanContextConfig config;
  const auto a = sc::make_scan_context(scans()[0], config);
  const auto b = sc::make_scan_context(scans()[5], config);
  for (auto _ : state) benchmark::DoNotOptimize(sc::distance(a, b, config).distance);
}
BENCHMARK(BM_ScanContextDistance)->Unit(benchmark::kMicrosecond);

void BM_ScanContextQuery(benchmark::State& state) {
  if (scans().empty()) return state.SkipWithError("../shared (KITTI 00 sample) not present");
  const sc::ScanContextConfig config;
  std::vector<sc::ScanContext> real;
  for (const auto& scan : scans()) real.push_back(sc::make_scan_context(scan, config));
  const std::size_t map_size = 4541;
  faiss::IndexFlatL2 keys(config.rings);
  std::vector<const sc::ScanContext*> map;
  for (std::size_t i = 0; i < map_size; ++i) {
    map.push_back(&real[i % real.size()]);
    keys.add(1, sc::ring_key(*map.back()).data());
  }
  std::vector<float> distances(static_cast<std::size_t>(config.candidates));
  std::vector<faiss::Index::idx_t> labels(static_cast<std::size_t>(config.candidates));
  std::size_t q = 0;
  for (auto _ : state) {
    const auto& query = real[q++ % real.size()];
    keys.search(1, sc::ring_key(query).data(), config.candidates, distances.data(), labels.data());
    double best = 2;
    for (const auto label : labels) {
      best = std::min(best,
                      sc::distance(query, *map[static_cast<std::size_t>(label)], config).distance);
    }
    benchmark::DoNotOptimize(best);
  }
  state.SetLabel("map of 4541 frames, 10 ring-key candidates");
}
BENCHMARK(BM_ScanContextQuery)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
