#pragma once
/// \file
/// What a backbone declares about itself and what it hands to a descriptor head.

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace lidarpr::model {

/// What a backbone file declares about itself (its TorchScript attributes).
struct BackboneInfo {
  std::filesystem::path path;   ///< The file as given
  std::uint64_t checksum = 0;   ///< checksum_file(path): identifies the weights in checkpoints
  std::string arch;             ///< e.g. "vitb16", "tiny"
  std::int64_t patch_size = 0;  ///< Pixels per patch side (16)
  std::int64_t embed_dim = 0;   ///< C, channels of the patch map and the CLS token
  std::vector<double> mean;     ///< ImageNet normalisation, RGB
  std::vector<double> std;
  std::int64_t parameter_count = 0;  ///< Backbone parameters (all frozen)
  /// String attributes named pretrain_* (written by `lidarpr pretrain`: what made the
  /// weights), by name; empty for other files.
  std::map<std::string, std::string> provenance;
};

/// Output of one backbone pass.
struct BackboneTokens {
  at::Tensor cls;        ///< [B, C] float32, final-norm CLS token
  at::Tensor patch_map;  ///< [B, C, H / patch, W / patch] float32, final-norm patch tokens
};

}  // namespace lidarpr::model
