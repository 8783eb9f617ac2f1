// Descriptor throughput of the place model (images/s) and peak memory, for the tiny preset
// and the ViT-B/16 architecture with random weights, at 256x256 (BEV / polar size); and
// BM_DescribePrecision: one image per call in each model.precision (fp32, bf16, int8) for
// tiny, ViT-S/16 and ViT-B/16 on 1 and 2 cores, at the paper's BEV / polar size (256x256),
// the quickstart's (128x128) and the paper's range image (96x512), with the backbone's
// GFLOP/s and the cores that really ran (process CPU time over wall time, MKL's and
// oneDNN's threads included).
//
//   build-*/benchmarks/model_bench [--benchmark_filter=...]
// Environment: LIDARPR_BENCH_DEVICE (default auto), LIDARPR_BENCH_DIR (where the exported
// backbones are cached; default the system temp folder).
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <torch/torch.h>

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include "bench_backbones.h"
#include "core/rng.h"
#include "model/backbone.h"
#include "model/compute_threads.h"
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

/// One model per preset and precision, kept for the whole run (loading ViT-B takes seconds).
lidarpr::model::PlaceModel& model_for(
    const std::string& preset,
    lidarpr::model::Precision precision = lidarpr::model::Precision::kFloat32) {
  static std::map<std::string, std::unique_ptr<lidarpr::model::PlaceModel>> models;
  auto& slot = models[preset + "/" + lidarpr::model::precision_names().name(precision)];
  if (!slot) {
    lidarpr::model::ModelConfig config;
    config.backbone = lidarpr::bench::backbone_file(preset);
    const char* device = std::getenv("LIDARPR_BENCH_DEVICE");
    config.device = device ? device : "auto";
    config.batch_size = 16;
    config.precision = precision;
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

/// Floating-point operations of one backbone pass over an `height` x `width` image: 2 per
/// multiply-add of every Linear layer (over N = patches + CLS + storage tokens) and of the
/// patch embedding, and the attention's two products (4 N^2 C per block).
double backbone_flops(lidarpr::model::Backbone& backbone, std::int64_t height, std::int64_t width) {
  const auto& info = backbone.info();
  auto& module = backbone.module();
  const double patches =
      static_cast<double>((height / info.patch_size) * (width / info.patch_size));
  const double tokens =
      patches + 1.0 + static_cast<double>(module.attr("num_storage_tokens").toInt());
  double flops = 0.0;
  for (const auto& item : module.named_modules()) {
    if (!item.value.hasattr("weight") || !item.value.attr("weight").isTensor()) continue;
    const auto weight = item.value.attr("weight").toTensor();
    if (weight.dim() == 2) flops += 2.0 * tokens * static_cast<double>(weight.numel());
    if (weight.dim() == 4) flops += 2.0 * patches * static_cast<double>(weight.numel());
  }
  const double depth = static_cast<double>(module.attr("depth").toInt());
  return flops + depth * 4.0 * tokens * tokens * static_cast<double>(info.embed_dim);
}

const char* const kPresets[] = {"tiny", "vits16", "vitb16"};
/// Image sizes [height, width]: the paper's BEV / polar (the projections' defaults), the
/// quickstart's BEV / polar, the paper's range image.
const std::int64_t kSizes[][2] = {{256, 256}, {128, 128}, {96, 512}};

/// Args: preset (0 tiny, 1 ViT-S/16, 2 ViT-B/16), precision (0 fp32, 1 bf16, 2 int8),
/// threads, image size (kSizes).
void BM_DescribePrecision(benchmark::State& state) {
  const std::string preset = kPresets[state.range(0)];
  const auto precision = static_cast<lidarpr::model::Precision>(state.range(1));
  const auto [height, width] = kSizes[state.range(3)];
  lidarpr::model::set_compute_threads(static_cast<int>(state.range(2)), precision);
  auto& model = model_for(preset, precision);
  torch::manual_seed(2);
  const auto image = torch::rand({1, 3, height, width});
  for (int i = 0; i < 3; ++i) model.describe(image);  // merge, first-run optimisation
  const std::clock_t cpu_start = std::clock();
  const auto wall_start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    auto d = model.describe(image);
    benchmark::DoNotOptimize(d.data_ptr<float>());
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  const double cpu = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  const double per_image = wall / static_cast<double>(state.iterations());
  state.counters["GFLOP_per_s"] = backbone_flops(model.backbone(), height, width) / per_image / 1e9;
  state.counters["cores_used"] = cpu / wall;
  state.counters["peak_rss_MiB"] = peak_rss_mib();
  state.SetLabel(fmt::format("{} {} {}x{} on {}, intra-op {}, OpenBLAS {}", preset,
                             lidarpr::model::precision_names().name(precision), height, width,
                             model.device().str(), torch::get_num_threads(),
                             lidarpr::model::openblas_threads()));
}

// Tiny first: peak memory is per process and only grows.
BENCHMARK(BM_DescribeTiny)->Arg(1)->Arg(16)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DescribeVitB16)
    ->Arg(1)
    ->Arg(16)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(5.0);
BENCHMARK(BM_DescribePrecision)
    ->ArgsProduct({{0, 1, 2}, {0, 1, 2}, {1, 2}, {0, 1, 2}})
    ->ArgNames({"preset", "precision", "threads", "size"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
