// Reading speed of each recording container against the KITTI folder its scans came from,
// in one run: every scan of a sequence read and decoded as the pipeline reads it
// (Sequence::load_scan), from page cache. scripts/rosbag_benchmark.sh writes the
// recordings (tests/rosbag's writers: the 34 KITTI 00 scans) into LIDARPR_BENCH_RECORDINGS
// and runs this; each *.bag, *.mcap, *.db3 (or ROS 2 bag folder) there is one benchmark.
// Needs ../shared/data (or LIDARPR_SHARED_DIR); skips without.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "bench_shared_data.h"
#include "data/open_sequence.h"

namespace {

namespace fs = std::filesystem;
using namespace lidarpr::data;

using lidarpr::bench::shared_data;

std::uint64_t bytes_on_disk(const fs::path& path) {
  if (!fs::is_directory(path)) return fs::file_size(path);
  std::uint64_t total = 0;
  for (const auto& entry : fs::recursive_directory_iterator(path)) {
    if (entry.is_regular_file()) total += entry.file_size();
  }
  return total;
}

/// Reads every scan of `config`'s sequence `name` per iteration; counters: scans/s, MB/s
/// of the files read (the recording, or the .bin files), MB/s of points delivered.
void read_every_scan(benchmark::State& state, const DatasetConfig& config,
                     const std::string& name) {
  const auto sequence = open_sequence(config, name);
  std::uint64_t file_bytes = 0;
  if (config.format == DatasetFormat::kRosbag) {
    file_bytes = bytes_on_disk(sequence->frame(0).scan_path);
  } else {
    for (const auto& frame : sequence->frames()) file_bytes += fs::file_size(frame.scan_path);
  }
  for (std::size_t i = 0; i < sequence->size(); ++i)
    benchmark::DoNotOptimize(sequence->load_scan(i));
  std::uint64_t point_bytes = 0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < sequence->size(); ++i) {
      const Scan scan = sequence->load_scan(i);
      point_bytes += scan.size() * sizeof(Point);
      benchmark::DoNotOptimize(scan.points.data());
    }
  }
  const auto iterations = static_cast<double>(state.iterations());
  state.counters["scans/s"] = benchmark::Counter(iterations * static_cast<double>(sequence->size()),
                                                 benchmark::Counter::kIsRate);
  state.counters["file_MB/s"] = benchmark::Counter(
      iterations * static_cast<double>(file_bytes) / 1e6, benchmark::Counter::kIsRate);
  state.counters["points_MB/s"] =
      benchmark::Counter(static_cast<double>(point_bytes) / 1e6, benchmark::Counter::kIsRate);
}

void BM_ReadKittiFolder(benchmark::State& state) {
  const auto data = shared_data();
  if (!data) {
    state.SkipWithError("../shared/data/kitti not present");
    return;
  }
  DatasetConfig config;
  config.root = (*data / "kitti").string();
  read_every_scan(state, config, "00");
}
BENCHMARK(BM_ReadKittiFolder)->Unit(benchmark::kMillisecond)->UseRealTime();

/// Opening: the container's index and each cloud's header, every pose message.
void open_recording(benchmark::State& state, const DatasetConfig& config, const std::string& name) {
  for (auto _ : state) benchmark::DoNotOptimize(open_sequence(config, name));
}

void register_recordings() {
  const char* folder = std::getenv("LIDARPR_BENCH_RECORDINGS");
  if (folder == nullptr || !fs::is_directory(folder)) return;
  std::vector<fs::path> recordings;
  for (const auto& entry : fs::directory_iterator(folder)) recordings.push_back(entry.path());
  std::sort(recordings.begin(), recordings.end());
  for (const auto& path : recordings) {
    DatasetConfig config;
    config.format = DatasetFormat::kRosbag;
    config.root = path.parent_path().string();
    config.sensor.model = "hdl64e";
    config.topics.points = "/points";
    config.topics.poses = "/odom";
    const std::string name = path.filename().string();
    benchmark::RegisterBenchmark(
        ("BM_ReadRecording/" + name).c_str(),
        [config, name](benchmark::State& state) { read_every_scan(state, config, name); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark(
        ("BM_OpenRecording/" + name).c_str(),
        [config, name](benchmark::State& state) { open_recording(state, config, name); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_recordings();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
