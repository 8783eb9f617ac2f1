#pragma once
/// \file
/// Configuration of `lidarpr pretrain` (YAML section `pretrain`): training every weight of
/// a backbone, so that a data-free setup (the quickstart) adapts features that exist, as
/// the paper adapts DINOv3's, instead of a random network's. Plain structs, no torch; the
/// YAML binding is config/schemas/pretrain_schema.h.

#include <string>
#include <vector>

#include "train/train_config.h"

namespace lidarpr::train {

struct PretrainConfig {
  /// Experiment configs, one per world (paths relative to the current directory, as every
  /// path of a config): each one's dataset, preprocess, projection and cache sections give
  /// the world's sessions and images, its `simulation` section the world when `simulate`.
  /// Positives and negatives pair frames of one world only.
  std::vector<std::string> worlds;
  /// Simulate each world (`lidarpr simulate` of its config) before caching it; false: the
  /// worlds are datasets that exist (real recordings, or simulated before).
  bool simulate = true;
  /// Projections the one backbone learns, taking turns step by step.
  std::vector<std::string> projections = {"bev", "polar", "range", "front"};
  /// The TorchScript backbone written (the starting weights are model.backbone's).
  std::string output = "models/pretrained.pt";
  int steps = 600;           ///< Optimiser steps in all, over every (world, projection) pool
  int batch_pairs = 16;      ///< Anchor-positive pairs per step; the other pairs are negatives
  double temperature = 0.1;  ///< InfoNCE temperature on cosine similarities
  double lr = 5e-4;          ///< AdamW learning rate of every weight (backbone and head)
  double weight_decay = 0.05;
  double grad_clip_norm = 1.0;  ///< Clip the global gradient L2 norm to this; 0 = off
  /// Turn every image by a random yaw on its tensor (train/tensor_yaw.h: a column roll for
  /// range and polar, quarter turns for a square BEV, none for the front view), anchor and
  /// positive independently. Without it the pairs show only the headings the sessions
  /// drove, and the features learnt break the rotation invariance a random network has.
  bool augment_rotation = true;
  /// Learning-rate factor per step (train.schedule's keys; epochs do not apply).
  ScheduleConfig schedule{ScheduleType::kCosine, 30, 0.05, 10, 0.1};
};

}  // namespace lidarpr::train
