#include "model/model_fixture.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/checksum.h"
#include "support/test_support.h"

namespace lidarpr::model::testing {

using lidarpr::testing::python_binary;
using lidarpr::testing::run_command;
using lidarpr::testing::source_dir;

std::optional<std::filesystem::path> tiny_backbone(int seed, std::string* why) {
  const auto script = source_dir() / "scripts" / "export_dinov3.py";
  const std::filesystem::path folder = LIDARPR_MODEL_TEST_DIR;
  std::filesystem::create_directories(folder);
  const auto target = folder / fmt::format("tiny-seed{}-{}.pt", seed, hex64(checksum_file(script)));
  // Checked before Python: importing torch costs seconds in every test process.
  if (std::filesystem::exists(target)) return target;
  if (!lidarpr::testing::python_has("torch")) {
    *why = fmt::format("'{}' cannot import torch: the export script cannot run, skipped",
                       python_binary());
    return std::nullopt;
  }
  // The script writes through a temporary file and a rename, so parallel tests are safe.
  const auto result =
      run_command(fmt::format("'{}' '{}' --random-init --preset tiny --seed {} -o '{}'",
                              python_binary(), script.string(), seed, target.string()));
  if (result.exit_code != 0) {
    ADD_FAILURE() << "export_dinov3.py failed:\n" << result.output;
    *why = "export failed";
    return std::nullopt;
  }
  return target;
}

ModelConfig tiny_config(const std::filesystem::path& backbone) {
  ModelConfig config;
  config.backbone = backbone.string();
  config.device = lidarpr::testing::test_device();
  config.head.netvlad.clusters = 8;
  config.head.netvlad.kmeans_samples_per_image = 16;
  config.lora.rank = 4;
  config.lora.alpha = 8.0;
  config.lora.dropout = 0.0;
  config.batch_size = 3;
  return config;
}

}  // namespace lidarpr::model::testing
