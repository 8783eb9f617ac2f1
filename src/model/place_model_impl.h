#pragma once
/// \file
/// PlaceModel's internals, shared by place_model.cpp and checkpoint.cpp.

#include <torch/nn/modules/conv.h>

#include <memory>
#include <optional>

#include "model/backbone.h"
#include "model/heads.h"
#include "model/lora.h"
#include "model/place_model.h"

namespace lidarpr::model {

struct PlaceModel::Impl {
  ModelConfig config;
  Rng rng;
  c10::Device device;
  std::unique_ptr<Backbone> backbone;
  std::unique_ptr<LoraAdapters> lora;
  std::shared_ptr<Head> head;
  std::optional<torch::nn::Conv2d> adapter;  ///< Only for channel counts other than 1 and 3
  Whitening whitening;
  at::Tensor mean, std;  ///< [1, 3, 1, 1] ImageNet normalisation on device
  bool training = false;
  ModelInput input;  ///< What it is trained on (checkpoints record it)

  Impl(const ModelConfig& cfg, std::uint64_t seed);
  /// Checks and converts images, adapts channels, normalises: [B, 3, H, W] on device.
  at::Tensor prepare(const at::Tensor& images);
  /// prepare + LoRA + backbone (float32, with autograd when training).
  BackboneTokens tokens(const at::Tensor& images);
  /// Head and whitening of `tokens`: the descriptors before normalisation.
  at::Tensor descriptors_of(const BackboneTokens& tokens);
};

}  // namespace lidarpr::model
