#include "recognition/scan_context_scan_describer.h"

#include <chrono>

#include "core/elapsed.h"
#include "core/error.h"

namespace lidarpr::recognition {

ScanContextScanDescriber::ScanContextScanDescriber(scancontext::ScanContextConfig config)
    : config_(config) {
  scancontext::check_config(config_);
  identity_.name = scancontext::describer_name(config_);
  identity_.dimension = static_cast<std::size_t>(config_.rings);
  identity_.projection_hash = scancontext::settings_hash(config_);
  // As describe::ScanContextDescriber writes them into a bank.
  reranking_.kind = bank::RerankKind::kScanContext;
  reranking_.parameters = scancontext::row_parameters(config_);
  reranking_.width = scancontext::row_width(config_);
}

std::vector<float> ScanContextScanDescriber::describe(const data::Scan& scan, StageTimes* times) {
  std::vector<float> row;
  return describe_with_row(scan, times, row);
}

std::vector<float> ScanContextScanDescriber::describe_with_row(const data::Scan& scan,
                                                               StageTimes* times,
                                                               std::vector<float>& row) {
  const auto start = std::chrono::steady_clock::now();
  scancontext::ScanContext context = scancontext::make_scan_context(scan, config_);
  auto key = scancontext::ring_key(context);
  row = std::move(context.values);
  if (times != nullptr) {
    times->describe_ms += milliseconds_since(start);
  }
  return key;
}

PlaceComparison ScanContextScanDescriber::compare(const float* query_row,
                                                  const float* candidate_row) const {
  const auto alignment =
      scancontext::distance(scancontext::context_of_row(query_row, config_),
                            scancontext::context_of_row(candidate_row, config_), config_);
  return {static_cast<float>(alignment.distance),
          scancontext::relative_yaw_deg(alignment, config_)};
}

}  // namespace lidarpr::recognition
