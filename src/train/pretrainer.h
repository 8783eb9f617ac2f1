#pragma once
/// \file
/// Pretraining of every weight of a TorchScript backbone (`lidarpr pretrain`): a stand-in
/// for weights pretrained elsewhere, made from worlds other than the one a model is later
/// adapted and evaluated on. The objective is metric learning across sessions: each step
/// takes anchor-positive pairs of one (world, projection) pool, and every other pair's
/// images of the step are negatives of an anchor (InfoNCE on cosine similarity, both
/// directions), except those closer than the negative distance, which are left out; each
/// image turns by a random yaw on its tensor (train/tensor_yaw.h), anchor and positive
/// independently, so that the features learn what a revisit from another heading keeps. The
/// pools take turns, so one backbone learns every projection. Deterministic on the CPU
/// for a seed. Torch stays behind the pimpl: this header is torch-free.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/output_config.h"
#include "data/ground_truth.h"
#include "model/model_config.h"
#include "train/frame_source.h"
#include "train/pretrain_config.h"
#include "train/tensor_yaw.h"
#include "train/train_config.h"

namespace lidarpr::train {

/// The frames of one world seen through one projection.
struct PretrainPool {
  std::string name;  ///< "<world>/<projection>", for logs and errors
  data::FrameSet frames;
  const FrameSource* images = nullptr;  ///< Index = frame; must outlive the pretrainer
  TupleConfig tuples;                   ///< The world's positive and negative thresholds
  /// How the pool's images turn under pretrain.augment_rotation (tensor_yaw_of).
  TensorYaw yaw = TensorYaw::kNone;
};

struct PretrainStep {
  std::int64_t step = 0;  ///< 1-based
  std::size_t pool = 0;   ///< Index into the pools
  double loss = 0.0;      ///< InfoNCE, mean of both directions
  /// Share of anchors whose nearest candidate in the step is their own positive.
  double accuracy = 0.0;
  double lr_factor = 1.0;
  double seconds = 0.0;
};

struct PretrainSummary {
  bool interrupted = false;
  std::vector<PretrainStep> steps;
  double seconds = 0.0;
};

struct PretrainerSettings {
  std::uint64_t seed = 1024;
  /// model.backbone holds the starting weights; the head must need no initialisation
  /// (mean_std, gem, cls); LoRA is not used (every weight trains).
  model::ModelConfig model;
  PretrainConfig pretrain;
  OutputConfig output;
};

class Pretrainer {
 public:
  /// Throws lidarpr::Error for a head that needs k-means, no pools, a pool without
  /// anchors (no positive within the world's positive distance), or pools whose images
  /// disagree with model.input_channels.
  Pretrainer(const PretrainerSettings& settings, std::vector<PretrainPool> pools);
  ~Pretrainer();
  Pretrainer(const Pretrainer&) = delete;
  Pretrainer& operator=(const Pretrainer&) = delete;

  /// Runs pretrain.steps steps, or until `stop` turns true (the step in progress ends).
  PretrainSummary run(const std::atomic<bool>& stop,
                      const std::function<void(const PretrainStep&)>& after_step = {});

  /// Writes the backbone, the starting file's TorchScript module with the trained
  /// weights, to `path` atomically; each (name, text) of `provenance` becomes a string
  /// attribute of the module (replacing one of that name).
  void save_backbone(const std::filesystem::path& path,
                     const std::vector<std::pair<std::string, std::string>>& provenance);

  /// Descriptors of frames `frames` of pool `pool` with the current weights, [N, D]
  /// row-major (the head's L2-normalised output), for checks.
  std::vector<float> describe(std::size_t pool, const std::vector<std::size_t>& frames);
  std::int64_t descriptor_dim() const;
  std::int64_t trainable_parameters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lidarpr::train
