#pragma once
/// \file
/// YAML binding of the trainer's TrainConfig (section `train`).

#include <algorithm>

#include "config/schema.h"
#include "train/train_config.h"

namespace lidarpr::config {

template <>
struct SchemaOf<train::TrainDataConfig> {
  static void describe(Fields<train::TrainDataConfig>& f) {
    using C = train::TrainDataConfig;
    f.add("sequences", &C::sequences, "training sequences; each one of dataset.sequences")
        .non_empty()
        .check(
            [](const std::vector<std::string>& v) {
              for (std::size_t i = 0; i < v.size(); ++i) {
                if (std::find(v.begin() + static_cast<std::ptrdiff_t>(i) + 1, v.end(), v[i]) !=
                    v.end())
                  return false;
              }
              return true;
            },
            "no sequence listed twice");
    f.add("frames", &C::frames, "train on the first N frames of each sequence (0 = all)").min(0);
    f.add("shared_frame", &C::shared_frame,
          "the sequences' poses share one world frame: positives and negatives across sequences");
    f.add("projection", &C::projection, "cached projection the model trains on")
        .one_of({"bev", "polar", "range", "front"});
    f.add_enum("blank_frames", &C::blank_frames,
               {{"refuse", train::BlankFrames::kRefuse}, {"skip", train::BlankFrames::kSkip}},
               "frames whose projection is blank: refuse to train, or leave them out of the "
               "training and validation pools with a warning listing them");
    f.add("workers", &C::workers, "threads assembling tuples ahead of the model").range(1, 256);
    f.add("prefetch_batches", &C::prefetch_batches, "batches assembled ahead of the model")
        .range(1, 1024);
  }
};

template <>
struct SchemaOf<train::TupleConfig> {
  static void describe(Fields<train::TupleConfig>& f) {
    using C = train::TupleConfig;
    f.add("positive_distance_m", &C::positive_distance_m, "positive: pose distance below this [m]")
        .greater_than(0.0);
    f.add("negative_distance_m", &C::negative_distance_m, "negative: pose distance above this [m]")
        .greater_than(0.0);
    f.add("negatives", &C::negatives, "negatives per tuple K").range(1, 1000);
    f.add("planar", &C::planar, "distances in x, y only (false: 3-D)");
    f.add("exclude_frames", &C::exclude_frames,
          "frames this close in frame id to the anchor are not its positives")
        .min(0);
    f.add("max_heading_difference_deg", &C::max_heading_difference_deg,
          "a positive's sensor must face within this angle of the anchor's (for views that "
          "do not see all around, e.g. the front view); 0 = any heading (the paper) [deg]")
        .range(0.0, 180.0);
    f.check(
        "negative_distance_m",
        [](const C& c) { return c.negative_distance_m > c.positive_distance_m; },
        "greater than positive_distance_m (a frame cannot be both positive and negative)");
  }
};

template <>
struct SchemaOf<train::MiningConfig> {
  static void describe(Fields<train::MiningConfig>& f) {
    using C = train::MiningConfig;
    f.add("enabled", &C::enabled,
          "hard-negative mining on a descriptor bank (off: random negatives)");
    f.add("first_epoch", &C::first_epoch, "first epoch that mines").min(0);
    f.add("every", &C::every, "mine again every this many epochs").range(1, 1000000);
    f.add("random_fraction", &C::random_fraction,
          "share of the negatives drawn at random instead of mined")
        .range(0.0, 1.0);
    f.add_enum(
        "positive", &C::positive,
        {{"random", train::PositiveChoice::kRandom}, {"nearest", train::PositiveChoice::kNearest}},
        "positive of a mined tuple: random, or nearest in descriptor space");
    f.add_enum("negative", &C::negative,
               {{"hardest", train::NegativeChoice::kHardest},
                {"semi_hard", train::NegativeChoice::kSemiHard}},
               "mined negatives: the nearest in descriptor space, or the nearest farther than the "
               "positive (semi-hard; avoids the collapse a weak start model gets from hardest)");
    f.add("bank_memory_mb", &C::bank_memory_mb,
          "descriptor banks above this [MiB] go to a memory-mapped scratch file in the run folder "
          "(0 = always)")
        .min(0);
  }
};

template <>
struct SchemaOf<train::AugmentConfig> {
  static void describe(Fields<train::AugmentConfig>& f) {
    using C = train::AugmentConfig;
    f.add("rotation", &C::rotation,
          "random yaw rotation through the projection's rotation support");
    f.add("rotation_min_rad", &C::rotation_min_rad, "lower end of the yaw range [rad]");
    f.add("rotation_max_rad", &C::rotation_max_rad, "upper end of the yaw range (exclusive) [rad]");
    f.add("rotate_all", &C::rotate_all, "rotate positive and negatives too (paper: anchor only)");
    f.add("point_dropout", &C::point_dropout,
          "share of the augmented images' points dropped before re-projection (0 = off)")
        .check([](double v) { return v >= 0.0 && v < 1.0; }, "in [0, 1)");
    f.add("point_jitter_m", &C::point_jitter_m,
          "std of the Gaussian noise on the augmented images' point coordinates [m] (0 = off)")
        .min(0.0);
    f.check(
        "rotation_max_rad", [](const C& c) { return c.rotation_max_rad > c.rotation_min_rad; },
        "greater than rotation_min_rad");
  }
};

template <>
struct SchemaOf<train::MultiSimilarityConfig> {
  static void describe(Fields<train::MultiSimilarityConfig>& f) {
    using C = train::MultiSimilarityConfig;
    f.add("alpha", &C::alpha, "scale of the positive pairs' term").greater_than(0.0).max(1000.0);
    f.add("beta", &C::beta, "scale of the negative pairs' term").greater_than(0.0).max(1000.0);
    f.add("lambda", &C::lambda, "similarity margin lambda (cosine similarity)").range(-1.0, 1.0);
    f.add("epsilon", &C::epsilon, "pair-mining margin (cosine similarity)").range(0.0, 2.0);
  }
};

template <>
struct SchemaOf<train::LossConfig> {
  static void describe(Fields<train::LossConfig>& f) {
    using C = train::LossConfig;
    f.add_enum("type", &C::type, train::loss_type_names().pairs(),
               "training loss: triplet (tuples, train.mining) or multi_similarity (place "
               "batches, train.place_batch; pairs mined in each batch)");
    f.add("margin", &C::margin, "triplet margin in descriptor distance (unit-norm descriptors)")
        .greater_than(0.0);
    f.add_enum("reduction", &C::reduction,
               {{"sum", train::LossReduction::kSum}, {"mean", train::LossReduction::kMean}},
               "how the K negatives' terms are combined");
    f.add("multi_similarity", &C::multi_similarity,
          "multi-similarity loss (type multi_similarity; Wang et al. 2019)");
    const auto only_triplet = [](const C& c) { return c.type == train::LossType::kTriplet; };
    f.only_with("margin", only_triplet, "with train.loss.type triplet");
    f.only_with("reduction", only_triplet, "with train.loss.type triplet");
    f.only_with(
        "multi_similarity", [](const C& c) { return c.type == train::LossType::kMultiSimilarity; },
        "with train.loss.type multi_similarity");
  }
};

template <>
struct SchemaOf<train::PlaceBatchConfig> {
  static void describe(Fields<train::PlaceBatchConfig>& f) {
    using C = train::PlaceBatchConfig;
    f.add("places", &C::places, "P: places per optimiser step").range(1, 100000);
    f.add("frames", &C::frames, "K: frames per place (a frame and K - 1 of its positives)")
        .range(2, 1000);
  }
};

template <>
struct SchemaOf<train::LoraGroupConfig> {
  static void describe(Fields<train::LoraGroupConfig>& f) {
    using C = train::LoraGroupConfig;
    f.add("lr", &C::lr, "learning rate of the LoRA group").greater_than(0.0);
    f.add("weight_decay", &C::weight_decay, "decoupled (AdamW) weight decay of the LoRA group")
        .min(0.0);
  }
};

template <>
struct SchemaOf<train::HeadGroupConfig> {
  static void describe(Fields<train::HeadGroupConfig>& f) {
    using C = train::HeadGroupConfig;
    f.add("lr", &C::lr, "learning rate of the head group").greater_than(0.0);
    f.add("weight_decay", &C::weight_decay, "decoupled (AdamW) weight decay of the head group")
        .min(0.0);
  }
};

template <>
struct SchemaOf<train::OptimizerConfig> {
  static void describe(Fields<train::OptimizerConfig>& f) {
    using C = train::OptimizerConfig;
    f.add("lora", &C::lora, "AdamW group of the LoRA adapters (paper: lr 1e-5, wd 0.04)");
    f.add("head", &C::head, "AdamW group of the head and input adapter (paper: lr 1e-3, wd 0.001)");
    f.add("beta1", &C::beta1, "AdamW beta1")
        .check([](double b) { return b >= 0 && b < 1; }, "in [0, 1)");
    f.add("beta2", &C::beta2, "AdamW beta2")
        .check([](double b) { return b >= 0 && b < 1; }, "in [0, 1)");
    f.add("eps", &C::eps, "AdamW epsilon").greater_than(0.0);
    f.add("grad_clip_norm", &C::grad_clip_norm, "clip the gradient L2 norm to this (0 = off)")
        .min(0.0);
  }
};

template <>
struct SchemaOf<train::ScheduleConfig> {
  static void describe(Fields<train::ScheduleConfig>& f) {
    using C = train::ScheduleConfig;
    f.add_enum("type", &C::type,
               {{"constant", train::ScheduleType::kConstant},
                {"cosine", train::ScheduleType::kCosine},
                {"step", train::ScheduleType::kStep}},
               "learning-rate schedule after the warm-up");
    f.add("warmup_steps", &C::warmup_steps, "linear warm-up over this many optimiser steps").min(0);
    f.add("min_factor", &C::min_factor, "cosine: lr factor at the last step").range(0.0, 1.0);
    f.add("step_epochs", &C::step_epochs, "step: decay every this many epochs").range(1, 1000000);
    f.add("gamma", &C::gamma, "step: lr factor per decay").greater_than(0.0);
  }
};

template <>
struct SchemaOf<train::ValidationConfig> {
  static void describe(Fields<train::ValidationConfig>& f) {
    using C = train::ValidationConfig;
    f.add("fraction", &C::fraction,
          "share of the training frames held out for validation (0 = off)")
        .check([](double v) { return v >= 0.0 && v < 1.0; }, "in [0, 1)");
    f.add("sequence", &C::sequence,
          "validation session queried against the training frames (empty: hold out fraction)");
    f.add("every", &C::every, "validate every this many epochs").range(1, 1000000);
    f.add("exclude_frames", &C::exclude_frames,
          "database frames this close in frame id to a query are not searched")
        .min(0);
  }
};

template <>
struct SchemaOf<train::DistributedConfig> {
  static void describe(Fields<train::DistributedConfig>& f) {
    using C = train::DistributedConfig;
    f.add_enum("backend", &C::backend, distributed::backend_names().pairs(),
               "collectives of data-parallel training: auto = NCCL for CUDA, Gloo for the CPU");
    f.add("timeout_s", &C::timeout_s,
          "a worker waiting longer than this for the others (rendezvous or collective) stops "
          "with an error naming its rank [s]")
        .greater_than(0.0);
    f.add("bucket_mb", &C::bucket_mb,
          "gradient bucket size: each bucket's all-reduce starts during backward once its "
          "gradients are there [MiB]")
        .greater_than(0.0);
  }
};

template <>
struct SchemaOf<train::TrainConfig> {
  static void describe(Fields<train::TrainConfig>& f) {
    using C = train::TrainConfig;
    f.add("data", &C::data, "training frames: sequences, frame count, projection, loader threads");
    f.add("tuples", &C::tuples, "pose-aware tuples: positive / negative thresholds, K");
    f.add("mining", &C::mining, "hard-negative mining schedule");
    f.add("augment", &C::augment, "rotation augmentation");
    f.add("loss", &C::loss, "triplet loss");
    f.add("optimizer", &C::optimizer, "AdamW with two parameter groups");
    f.add("schedule", &C::schedule, "learning-rate schedule and warm-up");
    f.add("validation", &C::validation, "Recall@1 on held-out frames or a held-out session");
    f.add("epochs", &C::epochs, "training epochs").range(1, 1000000);
    f.add("place_batch", &C::place_batch,
          "place batches of the multi-similarity loss (P places x K frames)");
    f.add("batch_tuples", &C::batch_tuples, "tuples per optimiser step").range(1, 100000);
    f.add("micro_batch_tuples", &C::micro_batch_tuples,
          "tuples per forward pass, gradients accumulated (0 = whole batch)")
        .min(0);
    f.add("autocast", &C::autocast, "mixed-precision forward on CUDA (ignored on CPU)");
    f.add("distributed", &C::distributed,
          "data-parallel training over torchrun's RANK / WORLD_SIZE / MASTER_ADDR / "
          "MASTER_PORT, or `lidarpr train --nproc-per-node N`");
    f.add("head_init_frames", &C::head_init_frames,
          "frames whose patch features initialise a NetVLAD head")
        .range(1, 1000000);
    f.check(
        "validation",
        [](const C& c) {
          const auto& train = c.data.sequences;
          return std::find(train.begin(), train.end(), c.validation.sequence) == train.end();
        },
        "validation.sequence not among data.sequences (validating on training frames measures "
        "nothing)");
    f.check(
        "validation",
        [](const C& c) { return c.validation.sequence.empty() || c.data.shared_frame; },
        "validation.sequence only with data.shared_frame: true (its poses are compared with the "
        "training frames' poses)");
    const auto triplet = [](const C& c) { return c.loss.type == train::LossType::kTriplet; };
    f.only_with(
        "place_batch", [triplet](const C& c) { return !triplet(c); },
        "with train.loss.type multi_similarity (the triplet loss trains on tuples)");
    f.only_with("batch_tuples", triplet,
                "with train.loss.type triplet (the multi-similarity loss: train.place_batch)");
    f.only_with("micro_batch_tuples", triplet,
                "with train.loss.type triplet (the multi-similarity loss mines pairs across the "
                "whole batch, which must then be one forward pass)");
  }
};

}  // namespace lidarpr::config
