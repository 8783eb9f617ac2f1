#pragma once
/// \file
/// What makes the descriptor bank of a dataset sequence: the place model over the
/// projection cache (SequenceDescriber), or the Scan Context baseline
/// (ScanContextDescriber). `lidarpr export`, `eval <config>` and `run` use this interface,
/// so every regime, protocol, bank store and plot works for both.

#include <memory>
#include <string>

#include "bank/bank.h"
#include "bank/descriptors.h"
#include "core/error.h"
#include "data/sequence.h"
#include "describe/describe_settings.h"

namespace lidarpr::describe {

/// Why a sequence is described: evaluation needs ground-truth poses (KITTI 11-21 and
/// other pose-less sequences are refused), an export does not (their poses are identity).
enum class Purpose { kEvaluation, kExport };

class BankDescriber {
 public:
  virtual ~BankDescriber() = default;

  /// The bank of dataset sequence `sequence`: descriptors [N, D], poses, timestamps, frame
  /// ids, meta (and re-ranking data for describers that re-rank).
  virtual bank::DescriptorBank describe(const std::string& sequence, Purpose purpose) = 0;

  /// The bank of `sequence` without descriptors (descriptors.rows = 0): poses, timestamps,
  /// frame ids and the meta describe() gives it. Opens the sequence, reads no scan.
  virtual bank::DescriptorBank frames_of(const std::string& sequence, Purpose purpose) const = 0;

  /// The name banks carry in meta.json ("dinov3-netvlad-bev", "scan_context-20x60").
  virtual std::string describer_name() const = 0;

  /// Makes describe() compute only this process's share of a data-parallel description
  /// (`lidarpr export --nproc-per-node`). Describers that cannot share refuse ranks > 1.
  virtual void share_work(bank::DescribeShare share) {
    if (share.ranks > 1) {
      fail(
          "{}: a description shared by {} processes is built for the place model only; run "
          "this export in one process",
          describer_name(), share.ranks);
    }
  }
};

/// Opens dataset sequence `name` to describe it: evaluation needs its poses, and a
/// sequence without frames is an error.
std::unique_ptr<data::Sequence> open_for_description(const DescribeSettings& settings,
                                                     const std::string& name, Purpose purpose);

/// The frames of `sequence` as a bank without descriptors: poses, timestamps, frame ids.
bank::DescriptorBank frames_bank(const data::Sequence& sequence);

struct DescribeOptions;

/// The describer `config.describer` names: the place model (with `options`) or Scan
/// Context (which takes no checkpoint: one given is an error).
std::unique_ptr<BankDescriber> make_bank_describer(const DescribeSettings& settings,
                                                   const DescribeOptions& options);

}  // namespace lidarpr::describe
