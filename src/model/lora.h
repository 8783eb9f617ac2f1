#pragma once
/// \file
/// LoRA (Hu et al. 2021) on the Linear layers of a TorchScript module, by
/// re-parameterisation: before each forward, every target's `weight` attribute is set to
/// W0 + (alpha / r) * B * (A masked by dropout), a tensor that carries autograd history
/// to A and B. This trains under LibTorch 1.13, where scripted modules cannot be rewired.
/// For inference the update is merged once into the weight and left there.

#include <torch/script.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/rng.h"
#include "model/model_config.h"

namespace lidarpr::model {

class LoraAdapters {
 public:
  /// Wraps every submodule of `module` whose dotted name matches `config.targets`
  /// (regex search) and that holds a 2-D `weight` (Linear layers: convolutions are
  /// skipped). A ~ U(-1/sqrt(in), 1/sqrt(in)) drawn from `rng`, B = 0, so an untrained
  /// adapter leaves the module's output unchanged. Throws lidarpr::Error when no
  /// Linear layer matches.
  LoraAdapters(torch::jit::Module module, const LoraConfig& config, Rng rng);

  /// Sets every target's weight to W0 + scale * B A (with autograd), applying the input-
  /// feature dropout when `training`. Called before each forward that is not merged.
  void apply(bool training);

  /// Writes W0 + scale * B A (detached) into the weights once; apply() is then skipped
  /// until unmerge(). A second merge() with A and B unchanged (their version counters)
  /// keeps the weights it wrote, so what is derived from them (model/reduced_precision.h)
  /// is not derived again per describe call.
  void merge();
  /// Marks the weights as not merged: the next apply() re-parameterises them again.
  void unmerge() { merged_ = false; }
  bool merged() const { return merged_; }

  /// Trainable tensors, A then B of each target: [r, in] and [out, r] float32.
  std::vector<at::Tensor> parameters() const;
  /// ("<submodule>.lora_A" | "<submodule>.lora_B", tensor) for checkpoints.
  std::vector<std::pair<std::string, at::Tensor>> named_parameters() const;
  /// Dotted names of the wrapped submodules, e.g. "blocks.0.attn.qkv".
  std::vector<std::string> target_names() const;
  /// The frozen original weight W0 [out, in] of a target.
  const at::Tensor& original_weight(const std::string& target) const;
  /// r * (in + out) summed over the targets.
  std::int64_t parameter_count() const;
  /// in * out summed over the targets (the weights LoRA adapts).
  std::int64_t adapted_weight_count() const;

  double scale() const { return scale_; }

 private:
  struct Target {
    std::string name;
    torch::jit::Module module;
    at::Tensor w0;  ///< [out, in], frozen
    at::Tensor a;   ///< [r, in], trainable
    at::Tensor b;   ///< [out, r], trainable, zero at start
  };

  at::Tensor dropout_mask(std::int64_t in_features, const at::Tensor& like);

 public:
  /// State of the dropout-mask generator (lidarpr::Rng::state()), for checkpoints: a resumed
  /// run draws the masks an uninterrupted one would.
  std::vector<std::uint64_t> dropout_rng_state() const { return dropout_rng_.state(); }
  void set_dropout_rng_state(const std::vector<std::uint64_t>& state) {
    dropout_rng_.set_state(state);
  }

 private:
  std::vector<Target> targets_;
  double scale_ = 1.0;
  double dropout_ = 0.0;
  bool merged_ = false;
  /// The version counters of every A and B at the last merge().
  std::vector<std::int64_t> merged_versions_;
  Rng dropout_rng_;
};

}  // namespace lidarpr::model
