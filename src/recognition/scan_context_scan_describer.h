#pragma once
/// \file
/// Scan Context (Kim and Kim, IROS 2018) as the online recognizer's describer: the ring key
/// is the descriptor the map searches, the full [rings, sectors] matrix the re-ranking row,
/// compared by the shifted Scan Context distance whose best shift is the yaw estimate. The
/// same descriptors and rows as a bank of `lidarpr export` with `describer: scan_context`
/// (describe/scan_context_describer.h), so such a bank is a map of this describer. Raw scans
/// in, as the original (no ground removal or ROI).

#include "recognition/scan_describer.h"
#include "scancontext/scan_context.h"

namespace lidarpr::recognition {

class ScanContextScanDescriber : public ScanDescriber {
 public:
  /// Throws lidarpr::Error for settings scancontext::check_config refuses.
  explicit ScanContextScanDescriber(scancontext::ScanContextConfig config);

  const DescriberIdentity& identity() const override { return identity_; }
  /// The ring key (rings floats, not normalised: searched as the original searches it).
  std::vector<float> describe(const data::Scan& scan, StageTimes* times = nullptr) override;
  bank::RerankData reranking() const override { return reranking_; }
  std::vector<float> describe_with_row(const data::Scan& scan, StageTimes* times,
                                       std::vector<float>& row) override;
  /// The Scan Context distance (in [0, 2]) and the yaw of its best shift.
  PlaceComparison compare(const float* query_row, const float* candidate_row) const override;

 private:
  scancontext::ScanContextConfig config_;
  DescriberIdentity identity_;
  bank::RerankData reranking_;
};

}  // namespace lidarpr::recognition
