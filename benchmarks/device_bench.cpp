// Descriptor throughput of the place model on one device, as JSON: images/s of
// PlaceModel::describe (host images in, host descriptors out, so the copies count) for
// every combination of image size, precision (fp32, bf16 autocast) and batch size.
// scripts/device_check.sh runs it on a GPU machine (ViT-B/16, random weights) and, reduced,
// on the CPU (the tiny preset); the training step is measured there through `lidarpr train`.
//
//   lidarpr_device_bench --backbone vitb16.pt --device cuda:0 --out describe.json
//       [--sizes 256x256,96x512] [--batches 1,32] [--precisions fp32,bf16] [--seconds 3]
//
// bf16 is skipped off CUDA (autocast is CUDA-only in lidarpr) and says so in the JSON.

#include <fmt/format.h>
#include <torch/torch.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/rng.h"
#include "model/place_model.h"

namespace {

using namespace lidarpr;

struct Size {
  std::int64_t height, width;
};

std::vector<Size> parse_sizes(const std::vector<std::string>& texts) {
  std::vector<Size> sizes;
  for (const auto& text : texts) {
    const auto x = text.find('x');
    if (x == std::string::npos) fail("--sizes: '{}' is not HxW (e.g. 256x256)", text);
    try {
      sizes.push_back({std::stoll(text.substr(0, x)), std::stoll(text.substr(x + 1))});
    } catch (const std::exception&) {
      fail("--sizes: '{}' is not HxW (e.g. 256x256)", text);
    }
    if (sizes.back().height % 16 != 0 || sizes.back().width % 16 != 0 || sizes.back().height < 16 ||
        sizes.back().width < 16) {
      fail("--sizes: {} must be positive multiples of the 16-px patch", text);
    }
  }
  return sizes;
}

/// Synchronises by construction: describe() returns host descriptors.
double images_per_second(model::PlaceModel& model, const at::Tensor& images, double seconds,
                         int* iterations) {
  for (int i = 0; i < 3; ++i) model.describe(images);  // warm-up: allocator, cuDNN, LoRA merge
  const auto start = std::chrono::steady_clock::now();
  double elapsed = 0.0;
  int n = 0;
  while (n < 3 || elapsed < seconds) {
    auto descriptors = model.describe(images);
    if (descriptors.size(0) != images.size(0)) fail("describe returned the wrong batch");
    ++n;
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  *iterations = n;
  return static_cast<double>(n) * static_cast<double>(images.size(0)) / elapsed;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Descriptor throughput of the place model on one device, as JSON"};
  std::string backbone, device = "auto", out;
  std::vector<std::string> size_texts{"256x256", "96x512"};
  std::vector<int> batches{1, 32};
  std::vector<std::string> precisions{"fp32", "bf16"};
  double seconds = 3.0;
  int clusters = 64;
  app.add_option("--backbone", backbone, "TorchScript backbone (scripts/export_dinov3.py)")
      ->required();
  app.add_option("--device", device, "auto, cpu, cuda or cuda:N");
  app.add_option("--out", out, "JSON file to write")->required();
  app.add_option("--sizes", size_texts, "image sizes HxW")->delimiter(',');
  app.add_option("--batches", batches, "batch sizes")->delimiter(',');
  app.add_option("--precisions", precisions, "fp32 and/or bf16 (CUDA autocast)")
      ->delimiter(',')
      ->check(CLI::IsMember({"fp32", "bf16"}));
  app.add_option("--seconds", seconds, "measured time per case [s]")->check(CLI::PositiveNumber);
  app.add_option("--clusters", clusters, "NetVLAD clusters")->check(CLI::Range(1, 4096));
  CLI11_PARSE(app, argc, argv);

  try {
    const auto sizes = parse_sizes(size_texts);
    nlohmann::json report;
    report["backbone"] = backbone;
    report["torch_threads"] = torch::get_num_threads();
    nlohmann::json cases = nlohmann::json::array();
    nlohmann::json skipped = nlohmann::json::array();
    int max_batch = 1;
    for (const int b : batches) max_batch = std::max(max_batch, b);
    for (const auto& precision : precisions) {
      model::ModelConfig config;
      config.backbone = backbone;
      config.device = device;
      config.batch_size = max_batch;
      config.autocast = precision == "bf16";
      config.autocast_dtype = model::AutocastType::kBFloat16;
      config.head.netvlad.clusters = clusters;
      model::PlaceModel model(config, 1024);
      report["device"] = model.device().str();
      report["descriptor_dim"] = model.descriptor_dim();
      if (config.autocast && !model.device().is_cuda()) {
        skipped.push_back(
            fmt::format("bf16: autocast is CUDA-only, the device is {}", model.device().str()));
        continue;
      }
      torch::manual_seed(1);
      Rng rng(1);
      model.initialize_head(model.sample_patch_features(torch::rand({4, 3, 256, 256}), rng));
      for (const auto& size : sizes) {
        for (const int batch : batches) {
          torch::manual_seed(2);
          const auto images = torch::rand({batch, 3, size.height, size.width});
          int iterations = 0;
          const double rate = images_per_second(model, images, seconds, &iterations);
          std::printf("%s %lldx%lld batch %d: %.1f images/s (%d passes)\n", precision.c_str(),
                      static_cast<long long>(size.height), static_cast<long long>(size.width),
                      batch, rate, iterations);
          std::fflush(stdout);
          cases.push_back({{"precision", precision},
                           {"height", size.height},
                           {"width", size.width},
                           {"batch", batch},
                           {"images_per_s", rate},
                           {"ms_per_batch", 1000.0 * batch / rate},
                           {"passes", iterations}});
        }
      }
    }
    report["describe"] = cases;
    report["skipped"] = skipped;
    atomic_write_file(out, report.dump(2) + "\n");
  } catch (const std::exception& error) {
    std::fprintf(stderr, "lidarpr_device_bench: %s\n", error.what());
    return 1;
  }
  return 0;
}
