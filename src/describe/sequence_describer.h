#pragma once
/// \file
/// Descriptor banks of whole sequences from the place model: the sequence is opened from
/// the config's `dataset` section, its projection-tensor cache is built or reused
/// (sections `preprocess`, `projection`, `cache`), and every frame is described by one
/// PlaceModel (section `model`) that all sequences of a SequenceDescriber share, so
/// database and query banks are comparable.
///
/// The model is either a trained checkpoint (`lidarpr train` writes `last`/`best`), or the
/// untrained model: LoRA B = 0 (the frozen backbone's output unchanged) and, for NetVLAD,
/// clusters from k-means over patch features of the first described sequence's own frames
/// (seeded by the config's `seed`), so "untrained vs trained" compares like with like.
/// That sequence is part of the describer's name, so banks of differently initialised
/// untrained models are never taken for one another.

#include <filesystem>
#include <memory>
#include <string>

#include "bank/bank.h"
#include "describe/bank_describer.h"
#include "describe/describe_settings.h"
#include "projection/types.h"

namespace lidarpr::describe {

struct DescribeOptions {
  /// Checkpoint written by PlaceModel::save_checkpoint; empty = the untrained model.
  std::filesystem::path checkpoint;
  /// Cached projection fed to the model ("bev", "polar", "range", "front"); empty = the
  /// one the model trains on, train.data.projection.
  std::string projection;
  /// Untrained NetVLAD: the sequence whose frames initialise the k-means clusters; empty =
  /// the first sequence described. The CLI sets the first sequence of the command (the
  /// database session of inter), so stored banks of one command share one model.
  std::string head_init_sequence;
};

class SequenceDescriber : public BankDescriber {
 public:
  /// Loads the backbone (model.backbone on model.device) and the checkpoint when given.
  /// Throws lidarpr::Error for a missing checkpoint file, a checkpoint made for another
  /// backbone or head, or an unknown projection name.
  SequenceDescriber(const DescribeSettings& settings, DescribeOptions options);
  ~SequenceDescriber() override;
  SequenceDescriber(const SequenceDescriber&) = delete;
  SequenceDescriber& operator=(const SequenceDescriber&) = delete;

  /// The bank of dataset sequence `sequence` (a name of dataset.sequences, e.g. "00"):
  /// descriptors [N, D] (L2-normalised when eval.normalize), T_world_sensor poses,
  /// timestamps [s], frame ids, and meta (describer, checkpoint checksum, projection
  /// hash, dataset format, sequence name). Computed in batches of eval.batch_size frames.
  bank::DescriptorBank describe(const std::string& sequence, Purpose purpose) override;

  /// The bank of `sequence` without descriptors (descriptors.rows = 0): poses, timestamps,
  /// frame ids and the meta (normalized included) describe() gives it. Opens the sequence (file
  /// lists, poses), no scans; refuses a sequence without poses for evaluation.
  bank::DescriptorBank frames_of(const std::string& sequence, Purpose purpose) const override;

  /// "dinov3-<head>-<projection>", with "-untrained" appended without a checkpoint,
  /// "-kmeans-<sequence>" for an untrained NetVLAD once its k-means sequence is known, and
  /// "-bf16" / "-int8" for a reduced model.precision.
  std::string describer_name() const override;
  void share_work(bank::DescribeShare share) override;
  projection::ProjectionKind projection() const;
  /// hex64 of the checkpoint file; empty for the untrained model.
  const std::string& checkpoint_checksum() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// hex64 of the preprocessing and projection settings that shape the tensors of `kind`
/// (independent of the dataset, so banks of different sequences can be compared).
std::string projection_hash(const DescribeSettings& settings, projection::ProjectionKind kind);

}  // namespace lidarpr::describe
