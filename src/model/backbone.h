#pragma once
/// \file
/// The frozen DINOv3 backbone: a TorchScript file written by scripts/export_dinov3.py,
/// loaded and checked against the contract the rest of the model relies on.

#include <torch/script.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "model/backbone_types.h"
#include "model/model_config.h"

namespace lidarpr::model {

class ReducedPrecisionBackbone;

class Backbone {
 public:
  /// Loads `path` onto `device`, freezes its parameters and checks the contract with a dummy
  /// forward (rank, channels, spatial size = input / patch). Throws lidarpr::Error for a
  /// missing file, a file that is not TorchScript, or a module that breaks the contract.
  Backbone(const std::filesystem::path& path, const c10::Device& device);
  ~Backbone();
  Backbone(Backbone&&) noexcept;
  Backbone& operator=(Backbone&&) noexcept;

  const BackboneInfo& info() const { return info_; }
  const c10::Device& device() const { return device_; }

  /// The scripted module (LoRA re-assigns its Linear weights).
  torch::jit::Module& module() { return module_; }

  /// images: [B, 3, H, W] float32 on device(), ImageNet-normalised, H and W multiples of
  /// patch_size (checked by the caller).
  BackboneTokens forward(const at::Tensor& images);

  /// The precision describe() runs in (model/reduced_precision.h); fp32 drops the reduced
  /// copy. Throws lidarpr::Error for int8 off the CPU. Training's forward() stays float32.
  void set_inference_precision(Precision precision);
  Precision inference_precision() const;

  /// forward() in the inference precision, for describing without gradients: the reduced
  /// weights are first re-derived from any Linear weight that changed (a LoRA merge).
  BackboneTokens infer(const at::Tensor& images);

 private:
  BackboneTokens tokens_of(const c10::IValue& output) const;

  std::unique_ptr<ReducedPrecisionBackbone> reduced_;
  BackboneInfo info_;
  c10::Device device_;
  torch::jit::Module module_;
};

/// Names of `module`'s parameters holding a NaN or infinity, in module order: the one
/// check the loader (refusing such a file) and the pretrainer (refusing to write one) share.
std::vector<std::string> non_finite_parameters(const torch::jit::Module& module);

}  // namespace lidarpr::model
