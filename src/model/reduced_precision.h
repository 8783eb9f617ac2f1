#pragma once
/// \file
/// The backbone for describing in bfloat16 or int8 (model.precision): a copy of the
/// TorchScript module with class types of its own (so rewriting its Linear layers leaves
/// the float32 module that LoRA trains untouched) and the float32 module's tensors.
///
/// - bf16: every Linear layer's weight is a bfloat16 copy and the forward runs under
///   autocast to bfloat16, so the matrix products run on the CPU's bf16 units (or CUDA's)
///   and the residual stream, the norms and the outputs stay float32.
/// - int8: every Linear layer's `aten::linear` is rewritten into LibTorch's dynamic
///   quantized product (`quantized::linear_dynamic`: the activations quantized per call,
///   the weight prepacked once, per output channel, symmetric, with nn.Linear's bias; a
///   bias the forward computes is added in float32).
///   CPU only: LibTorch has no CUDA kernel for it. The patch-embedding convolution, the
///   attention's products and the norms stay float32.
///
/// A Linear layer is a submodule with a 2-D `weight` whose forward calls aten::linear on it
/// (nn.Linear and export_dinov3.py's LinearKMaskedBias alike).

#include <torch/script.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "model/model_config.h"

namespace lidarpr::model {

class ReducedPrecisionBackbone {
 public:
  /// Copies `fp32` (a loaded backbone, not yet run) for `precision` (kBFloat16 or kInt8) on
  /// `device`. Throws lidarpr::Error naming `origin` (the file) when the module has no Linear
  /// layer to reduce, or for int8 on a device other than the CPU or a LibTorch without a
  /// quantized engine.
  ReducedPrecisionBackbone(const torch::jit::Module& fp32, Precision precision,
                           const c10::Device& device, const std::filesystem::path& origin);

  /// Re-derives the reduced weights of every layer whose float32 weight changed since the
  /// last call (a LoRA merge replaces them); returns how many were re-derived. The weights
  /// of the other layers (a LoRA-adapted patch embedding) are taken over as they are.
  std::size_t refresh();

  /// The copy's forward_tokens(images) output, under bf16 autocast for kBFloat16.
  c10::IValue forward_tokens(const at::Tensor& images);

  Precision precision() const { return precision_; }
  /// Dotted names of the reduced layers, e.g. "blocks.0.attn.qkv".
  std::vector<std::string> layer_names() const;

 private:
  struct Layer {
    std::string name;
    torch::jit::Module source;           ///< The float32 module's layer (its weight is read)
    torch::jit::Module copy;             ///< The copy's layer (its reduced weight is written)
    bool packs_bias = false;             ///< int8: the prepacked weight carries self.bias
    const void* derived_from = nullptr;  ///< TensorImpl of the weight last derived from
    std::int64_t derived_version = -1;   ///< ... and its version counter then
  };

  /// A layer kept in float32 whose `weight` the copy takes over from the float32 module.
  struct Mirrored {
    torch::jit::Module source, copy;
  };

  void derive(Layer& layer);

  Precision precision_;
  c10::Device device_;
  bool autocast_ = false;  ///< The forward runs under bf16 autocast
  torch::jit::Module copy_;
  std::vector<Layer> layers_;
  std::vector<Mirrored> mirrored_;
};

}  // namespace lidarpr::model
