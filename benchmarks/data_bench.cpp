// Data module figures: reading real KITTI scans from page cache (MB/s, scans/s), NCLT
// decode, opening a sequence, and ground-truth revisits of a 30k-frame trajectory.
// Needs ../shared/data (or LIDARPR_SHARED_DIR) for the file benchmarks; they skip without it.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <vector>

#include "bench_shared_data.h"
#include "data/ground_truth.h"
#include "data/open_sequence.h"
#include "data/record_file.h"
#include "data/scan_readers.h"

namespace {

namespace fs = std::filesystem;
using namespace lidarpr::data;

using lidarpr::bench::shared_data;

std::vector<fs::path> kitti_scans() {
  std::vector<fs::path> files;
  if (auto data = shared_data()) {
    for (const auto& entry : fs::directory_iterator(*data / "kitti/sequences/00/velodyne")) {
      files.push_back(entry.path());
    }
    std::sort(files.begin(), files.end());
  }
  return files;
}

void BM_ReadKittiScan(benchmark::State& state) {
  const auto files = kitti_scans();
  if (files.empty()) {
    state.SkipWithError("../shared/data/kitti not present");
    return;
  }
  for (const auto& file : files)
    benchmark::DoNotOptimize(read_kitti_scan(file));  // warm page cache
  std::size_t next = 0, bytes = 0;
  for (auto _ : state) {
    const Scan scan = read_kitti_scan(files[next]);
    bytes += scan.size() * sizeof(Point);
    benchmark::DoNotOptimize(scan.points.data());
    next = (next + 1) % files.size();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
  state.SetItemsProcessed(state.iterations());
  state.counters["scans/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ReadKittiScan)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_DecodeNclt(benchmark::State& state) {
  const auto data = shared_data();
  if (!data) {
    state.SkipWithError("../shared/data/nclt not present");
    return;
  }
  std::vector<unsigned char> buffer;
  const std::size_t count =
      read_record_file(*data / "nclt/2012-01-15/velodyne_sync/1326652795280148.bin",
                       kNcltRecordBytes, "NCLT", buffer);
  Scan scan;
  for (auto _ : state) {
    decode_nclt_records(buffer.data(), count, NcltAxes::kPaper, scan);
    benchmark::DoNotOptimize(scan.points.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * buffer.size()));
  state.counters["points/s"] = benchmark::Counter(static_cast<double>(state.iterations() * count),
                                                  benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DecodeNclt)->Unit(benchmark::kMicrosecond);

void BM_ReadNcltScan(benchmark::State& state) {
  const auto data = shared_data();
  if (!data) {
    state.SkipWithError("../shared/data/nclt not present");
    return;
  }
  const fs::path file = *data / "nclt/2012-01-15/velodyne_sync/1326652795280148.bin";
  for (auto _ : state) benchmark::DoNotOptimize(read_nclt_scan(file, NcltAxes::kPaper));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * fs::file_size(file)));
}
BENCHMARK(BM_ReadNcltScan)->Unit(benchmark::kMicrosecond);

void BM_OpenKittiSequence(benchmark::State& state) {
  const auto data = shared_data();
  if (!data) {
    state.SkipWithError("../shared/data/kitti not present");
    return;
  }
  DatasetConfig config;
  config.root = (*data / "kitti").string();
  for (auto _ : state) benchmark::DoNotOptimize(open_sequence(config, "00"));
}
BENCHMARK(BM_OpenKittiSequence)->Unit(benchmark::kMillisecond);

/// 30k frames, 1 m apart, looping 10 times around a 3 km circuit.
void BM_FindPositives(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  FrameSet set;
  const double r = 3000.0 / (2 * 3.14159265358979323846);
  for (std::size_t i = 0; i < n; ++i) {
    const double a = static_cast<double>(i) / r;
    set.positions.emplace_back(r * std::cos(a), r * std::sin(a), 0.0);
    set.times.push_back(0.1 * static_cast<double>(i));
    set.frame_ids.push_back(static_cast<std::int64_t>(i));
  }
  RevisitCriteria criteria;
  criteria.exclude_seconds = 30.0;
  for (auto _ : state) benchmark::DoNotOptimize(find_positives(set, set, criteria, true));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_FindPositives)->Arg(30000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
