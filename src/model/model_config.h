#pragma once
/// \file
/// Configuration of the place-recognition model (YAML section `model`): the TorchScript
/// DINOv3 backbone, its LoRA adapters, the input adapter and the descriptor head.
/// Plain structs, no torch: the config library binds them without linking the model.

#include <string>

#include "core/enum_names.h"

namespace lidarpr::model {

/// LoRA on the backbone's Linear layers (Hu et al. 2021): W = W0 + (alpha / rank) * B A.
struct LoraConfig {
  bool enabled = true;   ///< Off: the backbone stays entirely frozen
  int rank = 16;         ///< r (the paper's code: 16)
  double alpha = 32.0;   ///< Scale numerator; the update is scaled by alpha / r
  double dropout = 0.1;  ///< Probability of dropping an input feature of B A
  /// ECMAScript regex searched in submodule names: the attention and MLP linears of every
  /// block (the paper). Adding "patch_embed.proj" adapts the patch embedding too, which a
  /// random-init backbone (the quickstart) needs: it has no features to re-weight.
  std::string targets = "attn.(qkv|proj)|mlp.(fc1|fc2)";
};

enum class HeadType {
  kNetVlad,  ///< NetVLAD over patch tokens, K * C values
  kMeanStd,  ///< Per-channel spatial mean and standard deviation, 2 C values
  kGem,      ///< Generalised-mean pooling of patch tokens, C values
  kCls,      ///< The CLS token, C values
};

/// The heads' names as the config, checkpoints and describer names write them.
inline const EnumNames<HeadType>& head_type_names() {
  static const EnumNames<HeadType> names{{HeadType::kNetVlad, "netvlad"},
                                         {HeadType::kMeanStd, "mean_std"},
                                         {HeadType::kGem, "gem"},
                                         {HeadType::kCls, "cls"}};
  return names;
}

struct NetVladConfig {
  int clusters = 64;                  ///< K (the paper's code: 32)
  int kmeans_iterations = 20;         ///< Lloyd iterations of the centroid initialisation
  int kmeans_samples_per_image = 64;  ///< Patch features drawn from each initialisation image
};

struct GemConfig {
  double p = 3.0;       ///< Initial exponent (1 = mean pooling, large = max pooling)
  bool learn_p = true;  ///< Train p with the head
};

struct HeadConfig {
  HeadType type = HeadType::kNetVlad;
  NetVladConfig netvlad;
  GemConfig gem;
  /// PCA-whitening of the descriptor to this many dimensions, fitted on training
  /// descriptors after training; 0 keeps the head's own dimension.
  int whitening_dim = 0;
};

/// The reduced precision of CUDA autocast. bfloat16 keeps float32's exponent range, so the
/// training loss needs no scaling; float16 without a gradient scaler can underflow gradients.
enum class AutocastType { kBFloat16, kFloat16 };

struct ModelConfig {
  /// TorchScript backbone written by scripts/export_dinov3.py.
  std::string backbone = "models/dinov3_vitb16.pt";
  std::string device = "auto";  ///< auto (CUDA when available), cpu, cuda or cuda:N
  /// Channels of the projection tensors: 1 is replicated to RGB, 3 is used as is, any
  /// other count goes through a learned 1x1 convolution.
  int input_channels = 3;
  int batch_size = 16;    ///< Images per forward pass when computing descriptors
  bool autocast = false;  ///< Mixed precision for descriptors on CUDA (ignored on CPU)
  /// Precision of autocast (descriptors, and training's forward with train.autocast)
  AutocastType autocast_dtype = AutocastType::kBFloat16;
  LoraConfig lora;
  HeadConfig head;
};

/// What the images a model is trained on are: a checkpoint records it, and a describer
/// that loads the checkpoint compares it with its own (a model trained on BEV images does
/// not describe range images). Not a YAML key: set by the trainer from the experiment.
struct ModelInput {
  std::string projection;       ///< Projection kind ("bev", "polar", "range", "front")
  std::string projection_hash;  ///< projection::settings_hash (preprocessing and settings)
  bool empty() const { return projection.empty() && projection_hash.empty(); }
  bool operator==(const ModelInput& other) const {
    return projection == other.projection && projection_hash == other.projection_hash;
  }
  bool operator!=(const ModelInput& other) const { return !(*this == other); }
};

}  // namespace lidarpr::model
