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
  kMixVpr,   ///< MixVPR feature mixing (Ali-bey et al., WACV 2023), out_channels * out_rows
  kSalad,    ///< SALAD optimal-transport aggregation (Izquierdo & Civera, CVPR 2024), g + l m
  kBoq,      ///< Bag-of-Queries (Ali-bey et al., CVPR 2024), proj_channels * row_dim
};

/// The heads' names as the config, checkpoints and describer names write them.
inline const EnumNames<HeadType>& head_type_names() {
  static const EnumNames<HeadType> names{
      {HeadType::kNetVlad, "netvlad"}, {HeadType::kMeanStd, "mean_std"},
      {HeadType::kGem, "gem"},         {HeadType::kCls, "cls"},
      {HeadType::kMixVpr, "mixvpr"},   {HeadType::kSalad, "salad"},
      {HeadType::kBoq, "boq"}};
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

/// MixVPR (Ali-bey et al., WACV 2023): `depth` Feature-Mixer blocks over the flattened patch
/// map (each channel a row of its h w tokens: x + W2 ReLU(W1 LN(x))), then a channel
/// projection C -> out_channels and a row projection h w -> out_rows. The defaults are the
/// paper's 4096-D model. The token mixing is sized by the token grid, so a MixVPR head
/// describes images of the size it was built for (ModelConfig::image_height / image_width).
struct MixVprConfig {
  int depth = 4;            ///< Feature-Mixer blocks L
  double mlp_ratio = 1.0;   ///< Hidden width of a mixer's MLP, as a multiple of h w
  int out_channels = 1024;  ///< d: channels after the channel projection
  int out_rows = 4;         ///< r: rows after the row projection
};

/// SALAD (Izquierdo & Civera, CVPR 2024): a score MLP assigns every patch token to m
/// clusters or a learned dust bin by entropic optimal transport (Sinkhorn), the tokens'
/// reduced features (l channels) are summed per cluster and intra-normalised, and the
/// projected CLS token (g values) is concatenated in front. The defaults are the paper's.
struct SaladConfig {
  int clusters = 64;      ///< m
  int cluster_dim = 128;  ///< l: channels of a cluster's aggregated features
  int token_dim = 256;    ///< g: channels of the projected global (CLS) token
  int hidden = 512;       ///< Hidden width of the score, feature and token MLPs
  int iterations = 3;     ///< Sinkhorn iterations
  double dropout = 0.3;   ///< Dropout in the score and feature MLPs while training
  double dust_bin = 1.0;  ///< Initial dust-bin score z (learned)
};

/// Bag-of-Queries (Ali-bey et al., CVPR 2024): a 3x3 convolution projects the patch map to
/// proj_channels, then `layers` blocks each refine the tokens with a Transformer encoder
/// layer and let `queries` learned queries cross-attend to them; the blocks' outputs,
/// concatenated, are reduced to row_dim rows by a linear map. The defaults are the paper's
/// DINOv2 model (12288-D).
struct BoqConfig {
  int proj_channels = 384;  ///< P: token channels inside the blocks
  int queries = 64;         ///< Q: learned queries per block
  int layers = 2;           ///< L: blocks
  int row_dim = 32;         ///< R: rows of the final linear reduction (D = P R)
  int attention_heads = 0;  ///< Heads of every attention; 0 = P / 64 (the paper's choice)
};

struct HeadConfig {
  HeadType type = HeadType::kNetVlad;
  NetVladConfig netvlad;
  GemConfig gem;
  MixVprConfig mixvpr;
  SaladConfig salad;
  BoqConfig boq;
  /// PCA-whitening of the descriptor to this many dimensions, fitted on training
  /// descriptors after training; 0 keeps the head's own dimension.
  int whitening_dim = 0;
};

/// The reduced precision of CUDA autocast. bfloat16 keeps float32's exponent range, so the
/// training loss needs no scaling; float16 without a gradient scaler can underflow gradients.
enum class AutocastType { kBFloat16, kFloat16 };

/// The arithmetic of the backbone's Linear layers when describing (not when training, which
/// stays float32): a run-time choice on the same backbone file and checkpoint, recorded in
/// the describer's name, so that a map, bank or threshold of one precision is refused by a
/// describer of another.
enum class Precision {
  kFloat32,   ///< As exported
  kBFloat16,  ///< Linear weights in bfloat16, matrix products under autocast (CPU and CUDA)
  kInt8,      ///< Dynamic int8 quantization of the Linear layers (per-channel weights; CPU)
};

inline const EnumNames<Precision>& precision_names() {
  static const EnumNames<Precision> names{
      {Precision::kFloat32, "fp32"}, {Precision::kBFloat16, "bf16"}, {Precision::kInt8, "int8"}};
  return names;
}

/// What a describer's name ends with for `precision`: nothing for fp32 (the names banks and
/// maps carried before the setting existed), "-bf16" or "-int8" otherwise.
inline std::string precision_suffix(Precision precision) {
  return precision == Precision::kFloat32 ? "" : "-" + precision_names().name(precision);
}

struct ModelConfig {
  /// TorchScript backbone written by scripts/export_dinov3.py.
  std::string backbone = "models/dinov3_vitb16.pt";
  std::string device = "auto";  ///< auto (CUDA when available), cpu, cuda or cuda:N
  /// Channels of the projection tensors: 1 is replicated to RGB, 3 is used as is, any
  /// other count goes through a learned 1x1 convolution.
  int input_channels = 3;
  int batch_size = 16;  ///< Images per forward pass when computing descriptors
  /// Cores of the model's arithmetic, process-wide, across LibTorch's intra-op pool and
  /// OpenBLAS's (model/compute_threads.h); 0 leaves LibTorch's default (both at every core).
  int threads = 0;
  bool autocast = false;  ///< Mixed precision for descriptors on CUDA (ignored on CPU)
  /// Precision of autocast (descriptors, and training's forward with train.autocast)
  AutocastType autocast_dtype = AutocastType::kBFloat16;
  /// Precision of the backbone when describing (export, eval, the online recognizer).
  Precision precision = Precision::kFloat32;
  LoraConfig lora;
  HeadConfig head;
  /// The size of the images the model describes [px], set by the config from the
  /// projection it trains on (projection.<train.data.projection>), not a YAML key: a MixVPR
  /// head's token mixing is sized by it; 0 = unknown (every other head accepts any size).
  int image_height = 0;
  int image_width = 0;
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
