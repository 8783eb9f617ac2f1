#pragma once
/// \file
/// YAML binding of PretrainConfig (section `pretrain`, `lidarpr pretrain`).

#include <algorithm>
#include <string>
#include <vector>

#include "config/schema.h"
#include "config/schemas/train_schema.h"
#include "train/pretrain_config.h"

namespace lidarpr::config {

template <>
struct SchemaOf<train::PretrainConfig> {
  static void describe(Fields<train::PretrainConfig>& f) {
    using C = train::PretrainConfig;
    f.add("worlds", &C::worlds,
          "experiment configs of the pretraining worlds (one dataset each; positives and "
          "negatives never pair two worlds)");
    f.add("simulate", &C::simulate,
          "simulate each world from its `simulation` section before caching it (false: the "
          "worlds' datasets exist)");
    f.add("projections", &C::projections,
          "projections the one backbone learns, taking turns step by step")
        .non_empty()
        .check(
            [](const std::vector<std::string>& names) {
              for (std::size_t i = 0; i < names.size(); ++i) {
                const auto& name = names[i];
                if (name != "bev" && name != "polar" && name != "range" && name != "front")
                  return false;
                if (std::count(names.begin(), names.end(), name) > 1) return false;
              }
              return true;
            },
            "each one of bev, polar, range, front, none twice");
    f.add("output", &C::output, "TorchScript backbone written (the start is model.backbone)")
        .non_empty();
    f.add("steps", &C::steps, "optimiser steps in all; the (world, projection) pools take turns")
        .range(1, 100000000);
    f.add("batch_pairs", &C::batch_pairs,
          "anchor-positive pairs per step; every other pair's images are its negatives")
        .range(2, 100000);
    f.add("temperature", &C::temperature, "InfoNCE temperature on cosine similarities")
        .greater_than(0.0);
    f.add("lr", &C::lr, "AdamW learning rate of every backbone and head weight").greater_than(0.0);
    f.add("weight_decay", &C::weight_decay, "AdamW decoupled weight decay").min(0.0);
    f.add("grad_clip_norm", &C::grad_clip_norm,
          "clip the global gradient L2 norm to this (0 = off)")
        .min(0.0);
    f.add("augment_rotation", &C::augment_rotation,
          "turn each image by a random yaw on its tensor, anchor and positive independently: "
          "a column roll for range and polar, quarter turns for a square BEV, none for the "
          "front view");
    f.add("schedule", &C::schedule,
          "learning-rate factor per step (warm-up, then constant, cosine or step)");
  }
};

}  // namespace lidarpr::config
