#pragma once
/// \file
/// Configuration of the trainer (YAML section `train`). Plain structs with in-class
/// defaults: every number of the paper's training protocol (../shared/docs/paper-protocol.md)
/// is a key here with the paper's value as its default. The YAML binding is
/// config/schemas/train_schema.h; no torch, so the config library binds it without linking
/// the trainer.

#include <cstdint>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "core/output_config.h"
#include "distributed/backend.h"
#include "model/model_config.h"

namespace lidarpr::train {

/// Which frames the model trains on: the first `frames` frames (after dataset.selection)
/// of each training sequence, read as projection tensors from the cache.
/// Data-parallel training (`train.distributed`): the world comes from torchrun's
/// environment variables or from `lidarpr train --nproc-per-node N`.
struct DistributedConfig {
  distributed::Backend backend = distributed::Backend::kAuto;  ///< auto: NCCL on CUDA, else Gloo
  /// A collective (or the rendezvous) waiting longer than this fails with the rank named:
  /// a worker that died or hangs never hangs the others [s].
  double timeout_s = 300.0;
  /// Gradient buckets summed during backward (src/train/gradient_buckets.h) [MiB].
  double bucket_mb = 4.0;
};

/// What training does with frames whose projection is blank (`train.data.blank_frames`).
enum class BlankFrames { kRefuse, kSkip };

struct TrainDataConfig {
  /// Training sequences (each one of dataset.sequences); the paper trains on KITTI 00 alone.
  std::vector<std::string> sequences = {"00"};
  std::int64_t frames = 3000;  ///< First N frames of each (paper: 3000 of KITTI 00); 0 = all
  /// The sequences' poses share one world frame (sessions of one route: NCLT, HeLiPR,
  /// simulated sessions), so positives and negatives pair frames across sequences too.
  /// False (KITTI: every sequence starts at its own origin): frames of different
  /// sequences are never positives and always negatives of each other.
  bool shared_frame = false;
  std::string projection = "bev";  ///< Cached projection to train on: bev, polar, range, front
  /// Frames whose projection is blank (nothing in the ROI): refuse to train (the default:
  /// usually a wrong preprocess.roi), or leave them out of the pool with a warning that
  /// lists them (a view that legitimately sees nothing, e.g. the front view facing open
  /// ground).
  BlankFrames blank_frames = BlankFrames::kRefuse;
  int workers = 2;           ///< Threads assembling tuples ahead of the model
  int prefetch_batches = 4;  ///< Batches assembled ahead (bounds loader memory)
};

/// Pose-aware tuples: anchor, one positive, K negatives.
struct TupleConfig {
  double positive_distance_m = 5.0;  ///< Positive: pose distance < this [m]
  double negative_distance_m =
      10.0;             ///< Negative: pose distance > this [m]; must exceed the positive one
  int negatives = 10;   ///< K negatives per tuple
  bool planar = false;  ///< Distances in x, y only (false: 3-D)
  /// Temporal exclusion of positives: frames whose frame id differs from the anchor's by
  /// at most this are not positives (the same pass, not a revisit); 0 = only the anchor.
  int exclude_frames = 0;
  /// Heading-aware positives: a positive's sensor forward axis must lie within this angle
  /// of the anchor's [deg]; 0 = any heading (the paper). For a view that does not see all
  /// around (the front view's 90 degrees), a revisit from the opposite direction shares no
  /// scene with the anchor, so calling it a positive teaches noise. Frames turned away
  /// but close stay out of the negatives (they are within negative_distance_m).
  double max_heading_difference_deg = 0.0;
};

/// How the positive of a mined tuple is chosen.
enum class PositiveChoice {
  kRandom,   ///< a random true positive (the paper)
  kNearest,  ///< the true positive nearest in descriptor space (NetVLAD convention)
};

/// Which negatives a mined tuple takes from the bank.
enum class NegativeChoice {
  kHardest,  ///< the K nearest in descriptor space (the paper, NetVLAD)
  /// The K nearest among those farther than the tuple's positive (FaceNet's semi-hard
  /// negatives), completed by the next ones below it when there are fewer. Hardest
  /// negatives that already look closer than every positive (look-alike places, a weak
  /// start model) otherwise pull all descriptors together: the loss settles at K x margin.
  kSemiHard,
};

/// Hard-negative mining on a descriptor bank of the training pool.
struct MiningConfig {
  bool enabled = true;  ///< Off: random negatives every epoch
  int first_epoch = 0;  ///< First epoch that mines (paper: 0)
  int every = 2;        ///< Mine again every this many epochs (paper: 2)
  /// Share of the K negatives drawn at random among all negatives instead of mined
  /// (0 = all hardest, the paper).
  double random_fraction = 0.0;
  PositiveChoice positive = PositiveChoice::kRandom;
  NegativeChoice negative = NegativeChoice::kHardest;
  /// Descriptor banks (mining, validation) larger than this [MiB] are kept in a
  /// memory-mapped scratch file in the run folder instead of the heap; 0 = always on disk.
  int bank_memory_mb = 4096;
};

/// Augmentation through the projections' rotation support (rotate_projected), which
/// keeps the geometry of BEV / polar / range exact instead of rotating pixels blindly.
struct AugmentConfig {
  bool rotation = true;                         ///< Random in-plane (yaw) rotation
  double rotation_min_rad = 0.0;                ///< [rad] lower end of the yaw range
  double rotation_max_rad = 6.283185307179586;  ///< [rad] upper end (exclusive; paper: 2 pi)
  bool rotate_all = false;  ///< Rotate positive and negatives too (paper: the anchor only)
  /// Point augmentation of the same images (the anchor; all with rotate_all), re-projected
  /// from their scans: share of points dropped, and per-coordinate Gaussian noise [m].
  /// Off by default (the paper has none); on, every augmented image costs a re-projection.
  double point_dropout = 0.0;
  double point_jitter_m = 0.0;
};

enum class LossReduction { kSum, kMean };

enum class LossType {
  kTriplet,          ///< Tuples (anchor, positive, K negatives) with a margin (the paper)
  kMultiSimilarity,  ///< Place batches, pairs mined in the batch (Wang et al., CVPR 2019)
};

inline const EnumNames<LossType>& loss_type_names() {
  static const EnumNames<LossType> names{{LossType::kTriplet, "triplet"},
                                         {LossType::kMultiSimilarity, "multi_similarity"}};
  return names;
}

/// The multi-similarity loss over the cosine similarities S of a batch (Wang et al., CVPR
/// 2019, Eq. 12 and the mining of Eq. 10-11): a negative pair is kept when S + epsilon
/// exceeds the anchor's hardest positive, a positive pair when S - epsilon is below its
/// hardest negative; then (1/alpha) log(1 + sum_P exp(-alpha (S - lambda))) +
/// (1/beta) log(1 + sum_N exp(beta (S - lambda))), averaged over the batch's anchors.
struct MultiSimilarityConfig {
  double alpha = 2.0;    ///< Scale of the positive pairs
  double beta = 50.0;    ///< Scale of the negative pairs
  double lambda = 1.0;   ///< Similarity margin
  double epsilon = 0.1;  ///< Mining margin
};

/// The training loss on L2-normalised descriptors. Triplet: max(0, d(a,p) - d(a,n) +
/// margin), with d the Euclidean distance, summed or averaged over the K negatives, averaged
/// over tuples; its hard negatives come from train.mining. Multi-similarity: over place
/// batches (train.place_batch), mining its own pairs in each batch (train.mining unused).
struct LossConfig {
  LossType type = LossType::kTriplet;
  double margin = 0.1;  ///< Triplet margin in descriptor distance (unit norm: d in [0, 2])
  LossReduction reduction = LossReduction::kSum;  ///< Triplet: over the K negatives
  MultiSimilarityConfig multi_similarity;
};

/// Batches of P places x K frames (GSV-Cities' sampling), for the multi-similarity loss: a
/// place is an anchor frame and up to K - 1 of its true positives (train.tuples'
/// distances). MixVPR, SALAD and BoQ train with 120 x 4 on GPUs.
struct PlaceBatchConfig {
  int places = 16;  ///< P: places per optimiser step
  int frames = 4;   ///< K: frames per place (the anchor and K - 1 positives)
};

/// The AdamW group of the LoRA adapters (A and B). Separate types per group, so that each
/// carries the paper's values as its own in-class defaults.
struct LoraGroupConfig {
  double lr = 1e-5;            ///< Learning rate (paper: 1e-5)
  double weight_decay = 0.04;  ///< Decoupled weight decay (paper: 0.04)
};

/// The AdamW group of the head and the input adapter.
struct HeadGroupConfig {
  double lr = 1e-3;             ///< Learning rate (paper: 1e-3)
  double weight_decay = 0.001;  ///< Decoupled weight decay (paper: 0.001)
};

struct OptimizerConfig {
  LoraGroupConfig lora;
  HeadGroupConfig head;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double grad_clip_norm = 0.0;  ///< Clip the global gradient L2 norm to this; 0 = off
};

enum class ScheduleType { kConstant, kCosine, kStep };

/// Learning-rate factor applied to both groups' lr, per optimiser step.
struct ScheduleConfig {
  ScheduleType type = ScheduleType::kConstant;
  int warmup_steps = 0;     ///< Linear warm-up from 0 over this many optimiser steps
  double min_factor = 0.0;  ///< Cosine: factor at the last step
  int step_epochs = 10;     ///< Step: multiply by gamma every this many epochs
  double gamma = 0.1;       ///< Step: factor per decay
};

/// Validation (never on a test sequence): by default the last `fraction` of the training
/// frames are queries against the rest as database; with `sequence`, all frames of that
/// held-out session are queries against the training frames (another lane, another
/// direction, other changes: what place recognition is judged on, where the tail of the
/// training drive only measures re-recognising the same pass).
struct ValidationConfig {
  double fraction = 0.1;  ///< Share of the training frames held out (the last ones); 0 = off
  /// Validation session (one of dataset.sequences, not a training sequence, poses in the
  /// training sequences' frame: train.data.shared_frame). Empty: hold out `fraction`.
  std::string sequence;
  int every = 1;  ///< Validate every this many epochs (and after the last)
  /// Database frames whose frame id differs from the query's by at most this are not
  /// searched (the drive into the held-out block is not a revisit).
  int exclude_frames = 50;
};

struct TrainConfig {
  TrainDataConfig data;
  TupleConfig tuples;
  MiningConfig mining;
  AugmentConfig augment;
  LossConfig loss;
  PlaceBatchConfig place_batch;
  OptimizerConfig optimizer;
  ScheduleConfig schedule;
  ValidationConfig validation;
  int epochs = 50;       ///< Paper: 50
  int batch_tuples = 6;  ///< Tuples per optimiser step (paper: 6)
  /// Tuples per forward pass; gradients are accumulated over batch_tuples / micro_batch
  /// passes, so a batch that does not fit memory still trains. 0 = the whole batch.
  int micro_batch_tuples = 0;
  bool autocast = false;       ///< Mixed precision forward on CUDA (ignored on CPU)
  int head_init_frames = 256;  ///< Frames whose patch features initialise a NetVLAD head
  DistributedConfig distributed;
};

/// What the trainer needs of an experiment: its own section, the model it trains, the seed
/// and the output settings (progress bars). The trainer sees nothing else of the experiment
/// (dataset, caches, evaluation); ExperimentConfig gives it these through
/// training_settings() (config/experiment_config.h).
struct TrainerSettings {
  std::uint64_t seed = 1024;  ///< Seeds the model's LoRA init, tuples, mining and augmentation
  model::ModelConfig model;
  TrainConfig train;
  OutputConfig output;
  /// What the images are (projection kind and settings hash): checkpoints record it.
  model::ModelInput input;
};

}  // namespace lidarpr::train
