// Simulator throughput: one HDL-64E scan of the outdoor world, and the target,
// a 1000-frame HDL-64E sequence cast and written as KITTI with all hardware threads.
//   build-sim/benchmarks/sim_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <filesystem>

#include "sim/simulator.h"
#include "support/test_support.h"

namespace {

using namespace lidarpr;

sim::SimulationConfig outdoor(const std::string& sensor, int frames, sim::WorldPreset preset) {
  sim::SimulationConfig config;
  config.world = preset;
  config.sensor = sensor;
  config.trajectory.length = 800;
  config.trajectory.laps = 2;
  config.trajectory.frame_distance = 1.0;
  config.trajectory.max_frames = frames;
  config.sessions = {sim::SessionConfig{"00", false, 0.0, 0.0, true, true, true, 1.0}};
  return config;
}

void BM_Scan(benchmark::State& state, const std::string& sensor, sim::WorldPreset preset) {
  const sim::Simulation simulation(outdoor(sensor, 200, preset), 1024);
  std::size_t frame = 0, points = 0;
  for (auto _ : state) {
    const auto scan = simulation.scan(0, frame);
    points += scan.size();
    frame = (frame + 7) % simulation.sessions()[0].frames.size();
    benchmark::DoNotOptimize(scan.points.data());
  }
  const double rays =
      static_cast<double>(simulation.sensor().rings()) * simulation.sensor().azimuth_samples;
  state.counters["rays/s"] = benchmark::Counter(rays * static_cast<double>(state.iterations()),
                                                benchmark::Counter::kIsRate);
  state.counters["points"] = static_cast<double>(points) / static_cast<double>(state.iterations());
}
BENCHMARK_CAPTURE(BM_Scan, hdl64e_outdoor, std::string("hdl64e"), sim::WorldPreset::kOutdoor)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Scan, hdl64e_warehouse, std::string("hdl64e"), sim::WorldPreset::kWarehouse)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Scan, vlp16_outdoor, std::string("vlp16"), sim::WorldPreset::kOutdoor)
    ->Unit(benchmark::kMillisecond);

// The target: 1000 frames, HDL-64E, KITTI files on disk, all threads.
void BM_Sequence1000(benchmark::State& state) {
  for (auto _ : state) {
    lidarpr::testing::TempDir dir;
    auto config = outdoor("hdl64e", 1000, sim::WorldPreset::kOutdoor);
    config.root = (dir / "kitti").string();
    const sim::Simulation simulation(config, 1024);
    const auto summary = simulation.write();
    state.counters["frames"] = static_cast<double>(summary.frames);
    state.counters["points/frame"] =
        static_cast<double>(summary.points) / static_cast<double>(summary.frames);
  }
}
BENCHMARK(BM_Sequence1000)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
