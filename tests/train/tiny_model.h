#pragma once
// The tiny random-init DINOv3 backbone for the trainer tests, exported once by
// scripts/export_dinov3.py into the build folder (keyed by the script's checksum), and an
// TrainerSettings that train it on small synthetic images in a few seconds.

#include <fmt/format.h>

#include <filesystem>
#include <optional>
#include <string>

#include "core/checksum.h"
#include "support/test_support.h"
#include "train/train_config.h"

namespace lidarpr::train::testing {

inline std::optional<std::filesystem::path> tiny_backbone(std::string* why) {
  static const bool has_torch = lidarpr::testing::python_has("torch");
  if (!has_torch) {
    *why = "python has no torch: the tiny backbone cannot be exported, skipped";
    return std::nullopt;
  }
  const auto script = lidarpr::testing::source_dir() / "scripts" / "export_dinov3.py";
  const std::filesystem::path folder = LIDARPR_TRAIN_TEST_DIR;
  std::filesystem::create_directories(folder);
  const auto target = folder / fmt::format("tiny-seed3-{}.pt", hex64(checksum_file(script)));
  if (std::filesystem::exists(target)) return target;
  const auto result = lidarpr::testing::run_command(
      fmt::format("'{}' '{}' --random-init --preset tiny --seed 3 -o '{}'",
                  lidarpr::testing::python_binary(), script.string(), target.string()));
  if (result.exit_code != 0) {
    *why = "export_dinov3.py failed: " + result.output;
    return std::nullopt;
  }
  return target;
}

/// Tiny model on the CPU, small tuples (K = 3), a few epochs, no progress output.
inline TrainerSettings tiny_experiment(const std::filesystem::path& backbone) {
  TrainerSettings config;
  config.seed = 11;
  config.output.progress = ProgressMode::kOff;
  config.model.backbone = backbone.string();
  config.model.device = lidarpr::testing::test_device();
  config.model.input_channels = 3;
  config.model.batch_size = 16;
  config.model.head.netvlad.clusters = 4;
  config.model.head.netvlad.kmeans_samples_per_image = 8;
  config.model.lora.rank = 4;
  config.model.lora.alpha = 8.0;
  // LoRA's dropout masks come from the model's own generator, whose state the model API
  // does not expose, so resume equivalence is tested without dropout.
  config.model.lora.dropout = 0.0;
  auto& t = config.train;
  t.tuples.negatives = 3;
  t.tuples.exclude_frames = 5;
  t.epochs = 3;
  t.batch_tuples = 4;
  t.micro_batch_tuples = 2;
  t.head_init_frames = 16;
  t.validation.fraction = 0.25;
  t.validation.exclude_frames = 5;
  t.optimizer.lora.lr = 1e-3;
  t.optimizer.head.lr = 1e-2;
  t.data.workers = 2;
  return config;
}

}  // namespace lidarpr::train::testing

#define LIDARPR_REQUIRE_TINY_BACKBONE(var)                                    \
  std::string var##_why;                                                      \
  auto var##_optional = ::lidarpr::train::testing::tiny_backbone(&var##_why); \
  if (!var##_optional) LIDARPR_SKIP() << var##_why;                           \
  const std::filesystem::path var = *var##_optional
