#include "describe/bank_describer.h"

#include "core/error.h"
#include "describe/scan_context_describer.h"
#include "describe/sequence_describer.h"

namespace lidarpr::describe {

std::unique_ptr<BankDescriber> make_bank_describer(const ExperimentConfig& config,
                                                   const DescribeOptions& options) {
  if (config.describer == DescriberKind::kScanContext) {
    if (!options.checkpoint.empty()) {
      fail("describer: scan_context is training-free: --checkpoint {} has no meaning for it",
           options.checkpoint.string());
    }
    return std::make_unique<ScanContextDescriber>(config);
  }
  return std::make_unique<SequenceDescriber>(config, options);
}

}  // namespace lidarpr::describe
