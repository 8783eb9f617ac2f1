#pragma once
/// \file
/// What the describe module reads of an experiment: the sections that make a sequence's
/// descriptor bank, copied out of the experiment config (config::describe_settings), as the
/// trainer takes TrainerSettings. describe never sees the whole config.

#include <cstdint>
#include <string>

#include "core/output_config.h"
#include "data/dataset_config.h"
#include "describe/describer_kind.h"
#include "eval/eval_config.h"
#include "model/model_config.h"
#include "projection/projection_config.h"
#include "projection/rerank_config.h"
#include "scancontext/scan_context_config.h"

namespace lidarpr::describe {

struct DescribeSettings {
  std::uint64_t seed = 1024;    ///< `seed`: LoRA A and the untrained NetVLAD's k-means draws
  data::DatasetConfig dataset;  ///< `dataset`: the sequences described
  projection::PreprocessConfig preprocess;          ///< `preprocess`
  projection::ProjectionConfig projection;          ///< `projection`
  projection::CacheConfig cache;                    ///< `cache`: where the tensors are cached
  DescriberKind describer = DescriberKind::kModel;  ///< `describer`
  model::ModelConfig model;                         ///< `model`
  scancontext::ScanContextConfig scan_context;      ///< `scan_context`
  projection::RerankConfig rerank;                  ///< `rerank`
  /// `train.data.projection`: the projection the model is fed when no other is named.
  std::string model_projection = "bev";
  /// `train.head_init_frames`: frames whose patch features initialise an untrained NetVLAD.
  int head_init_frames = 256;
  /// The rendered config keys that fix an untrained model's descriptors beside its backbone
  /// (seed, model.input_channels, model.lora, model.head, train.head_init_frames): hashed
  /// with the backbone's checksum into every bank's meta.model_hash.
  std::string model_keys;
  OutputConfig output;    ///< `output`: progress display
  eval::EvalConfig eval;  ///< `eval`: batch size, normalisation, the regime of evaluate_model
};

}  // namespace lidarpr::describe
