#pragma once
/// \file
/// Tiny DINOv3 backbones for the model tests, exported at test time by
/// scripts/export_dinov3.py (no weights can be downloaded) and cached in the build folder
/// under a name that includes the script's checksum, so editing the script re-exports.

#include <filesystem>
#include <optional>
#include <string>

#include "model/model_config.h"
#include "support/test_support.h"

namespace lidarpr::model::testing {

/// Path of the tiny preset exported with `seed`, or nullopt (with `why` set) when
/// /usr/bin/python3 has no torch.
std::optional<std::filesystem::path> tiny_backbone(int seed, std::string* why);

/// A ModelConfig on the CPU using `backbone`, with a small NetVLAD for fast tests.
ModelConfig tiny_config(const std::filesystem::path& backbone);

}  // namespace lidarpr::model::testing

/// Skips the test when the export script cannot run (no torch in Python).
#define LIDARPR_REQUIRE_TINY_BACKBONE(var, seed)                                    \
  std::string var##_why;                                                            \
  auto var##_optional = ::lidarpr::model::testing::tiny_backbone(seed, &var##_why); \
  if (!var##_optional) LIDARPR_SKIP() << var##_why;                                 \
  const std::filesystem::path var = *var##_optional
