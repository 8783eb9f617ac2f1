#pragma once
/// \file
/// The Scan Context baseline as a BankDescriber: each frame's scan becomes its Scan Context
/// (scancontext/scan_context.h); the bank's descriptors are the ring keys (searched as
/// they are, not normalised, like the original's KD-tree), its re-ranking data the full
/// matrices, so evaluate() takes `scan_context.candidates` ring-key candidates and picks
/// among them by the Scan Context distance. Training-free: no cache, no model.

#include <string>

#include "describe/bank_describer.h"

namespace lidarpr::describe {

class ScanContextDescriber : public BankDescriber {
 public:
  /// Throws lidarpr::Error for bad scan_context settings.
  explicit ScanContextDescriber(const DescribeSettings& settings);

  bank::DescriptorBank describe(const std::string& sequence, Purpose purpose) override;
  bank::DescriptorBank frames_of(const std::string& sequence, Purpose purpose) const override;
  /// "scan_context-<rings>x<sectors>".
  std::string describer_name() const override;

 private:
  /// frames_bank() of the opened `sequence` with the meta of its bank.
  bank::DescriptorBank frames_with_meta(const data::Sequence& sequence,
                                        const std::string& name) const;

  DescribeSettings settings_;
  std::string settings_hash_;  ///< hex64 of every scan_context key: the banks' projection_hash
};

}  // namespace lidarpr::describe
