// Descriptor throughput of the place model (images/s) and peak memory, for the tiny preset
// and the ViT-B/16 architecture with random weights, at 256x256 (BEV / polar size).
//
//   build-*/benchmarks/model_bench [--benchmark_filter=...]
// Environment: LIDARPR_BENCH_DEVICE (default auto), LIDARPR_BENCH_DIR (where the exported
// backbones are cached; default the system temp folder).
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <torch/torch.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include "bench_backbones.h"
#include "core/rng.h"
#include "model/place_model.h"

namespace {

/// Peak resident memory of the process [MiB] (VmHWM).
double peak_rss_mib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return 0.0;
}

/// One model per preset, kept for the whole run (loading ViT-B takes seconds).
lidarpr::model::PlaceModel& model_for(const std::string& preset) {
  static std::map<std::string, std::unique_ptr<lidarpr::model::PlaceModel>> models;
  auto& slot = models[preset];
  if (!slot) {
    lidarpr::model::ModelConfig config;
    config.backbone = lidarpr::bench::backbone_file(preset);
    const char* device = std::getenv("LIDARPR_BENCH_DEVICE");
    config.device = device ? device : "auto";
    config.batch_size = 16;
    config.head.netvlad.clusters = 64;
    slot = std::make_unique<lidarpr::model::PlaceModel>(config, 1024);
    torch::manual_seed(1);
    lidarpr::Rng rng(1);
    slot->initialize_head(slot->sample_patch_features(torch::rand({4, 3, 256, 256}), rng));
  }
  return *slot;
}

void describe(benchmark::State& state, const std::string& preset) {
  auto& model = model_for(preset);
  const auto batch = state.range(0);
  torch::manual_seed(2);
  const auto images = torch::rand({batch, 3, 256, 256});
  model.describe(images);  // warm-up: merges LoRA, first-run graph optimisation
  for (auto _ : state) {
    auto d = model.describe(images);
    benchmark::DoNotOptimize(d.data_ptr<float>());
  }
  state.SetItemsProcessed(state.iterations() * batch);
  state.counters["peak_rss_MiB"] = peak_rss_mib();
  state.counters["descriptor_dim"] = static_cast<double>(model.descriptor_dim());
  state.SetLabel(
      fmt::format("{} on {}, {} threads", preset, model.device().str(), torch::get_num_threads()));
}

void BM_DescribeTiny(benchmark::State& state) {
  describe(state, "tiny");
}
void BM_DescribeVitB16(benchmark::State& state) {
  describe(state, "vitb16");
}

// Tiny first: peak memory is per process and only grows.
BENCHMARK(BM_DescribeTiny)->Arg(1)->Arg(16)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DescribeVitB16)
    ->Arg(1)
    ->Arg(16)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(5.0);

}  // namespace

BENCHMARK_MAIN();
