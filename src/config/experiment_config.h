#pragma once
/// \file
/// The root of an experiment's configuration: one section per module, each owned by that
/// module (its struct lives with the module, its YAML binding in config/experiment.cpp).
/// Sections join here as their modules land.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "config/run_config.h"
#include "core/output_config.h"
#include "data/dataset_config.h"
#include "describe/describer_kind.h"
#include "describe/ensemble_config.h"
#include "eval/eval_config.h"
#include "model/model_config.h"
#include "posegraph/pose_graph_config.h"
#include "projection/projection_config.h"
#include "projection/rerank_config.h"
#include "recognition/loop_config.h"
#include "scancontext/scan_context_config.h"
#include "sim/sim_config.h"
#include "train/pretrain_config.h"
#include "train/train_config.h"

namespace lidarpr {

struct ExperimentConfig {
  std::string experiment = "default";  ///< Names the run folder: <output.root>/<experiment>/...
  std::uint64_t seed = 1024;           ///< Seeds every random draw (the paper's code uses 1024)
  OutputConfig output;
  data::DatasetConfig dataset;  ///< Scan source: format, root, sequences, sensor, ground truth
  projection::PreprocessConfig preprocess;          ///< ROI, ground removal, voxels, curvature
  projection::ProjectionConfig projection;          ///< BEV, polar, range and front-view tensors
  projection::CacheConfig cache;                    ///< Projection-tensor cache of `lidarpr cache`
  DescriberKind describer = DescriberKind::kModel;  ///< The place model, Scan Context, an ensemble
  describe::EnsembleConfig ensemble;                ///< The members of `describer: ensemble`
  model::ModelConfig model;                         ///< Backbone, LoRA and descriptor head
  scancontext::ScanContextConfig scan_context;      ///< The Scan Context baseline
  projection::RerankConfig rerank;   ///< The model's candidates re-ranked by their images' layout
  train::TrainConfig train;          ///< Tuples, mining, optimiser, checkpoints of `lidarpr train`
  sim::SimulationConfig simulation;  ///< Synthetic datasets written by `lidarpr simulate`
  RunConfig run;                     ///< Stages of `lidarpr run` and their shared outputs
  recognition::LoopConfig loop;      ///< Online recognition: policy, verification, map index
  posegraph::PoseGraphSettings pose_graph;  ///< The pose graph of `lidarpr loop --optimize`
  train::PretrainConfig pretrain;  ///< `lidarpr pretrain`: a backbone trained on other worlds
  // eval stays last: with a member after it GCC 12 reports a false -Wmaybe-uninitialized
  // on eval.intra.split when a default ExperimentConfig is built.
  eval::EvalConfig eval;  ///< Retrieval regimes, metrics, batch evaluation
  /// With `describer: ensemble`: each member's whole config (this one with the member's
  /// `set` applied), resolved by config::load_experiment; not a YAML key.
  std::vector<std::shared_ptr<const ExperimentConfig>> ensemble_members;
};

/// The parts of `config` the trainer reads.
inline train::TrainerSettings training_settings(const ExperimentConfig& config) {
  return {config.seed, config.model, config.train, config.output, {}};
}

}  // namespace lidarpr
