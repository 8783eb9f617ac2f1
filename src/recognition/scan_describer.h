#pragma once
/// \file
/// One scan in, one global descriptor out: what the online recognizer needs of a describer
/// (the place model over one projection, or a training-free baseline).

#include <cstddef>
#include <string>
#include <vector>

#include "bank/describer_identity.h"
#include "data/scan.h"

namespace lidarpr::recognition {

/// Wall time of the stages of one scan [ms]; a stage that did not run stays 0.
struct StageTimes {
  double preprocess_ms = 0;  ///< ROI, ground removal, curvature
  double project_ms = 0;     ///< The 2-D projection
  double describe_ms = 0;    ///< The model's forward pass (or a baseline's descriptor)
  double search_ms = 0;      ///< Candidate gating and the index search
  /// Geometric verification of the accepted candidate: the scan's voxel cloud in process(),
  /// then the registration (in the worker when asynchronous) and, the first time a cloud is
  /// registered, its plane normals
  double verify_ms = 0;
  /// Waiting in the verification worker's queue (not work, not in total_ms())
  double queue_ms = 0;
  double total_ms() const {
    return preprocess_ms + project_ms + describe_ms + search_ms + verify_ms;
  }
};

/// What identifies the descriptors a describer makes (eval/describer_identity.h): two
/// describers with the same identity give interchangeable descriptors (a map made by one is
/// searched with the other). Its fields are those of a descriptor bank's meta.json, so a
/// bank written by `lidarpr export` is a map of the same describer.
using bank::DescriberIdentity;

class ScanDescriber {
 public:
  virtual ~ScanDescriber() = default;
  virtual const DescriberIdentity& identity() const = 0;
  /// L2-normalised descriptor of `scan` (identity().dimension floats). Throws lidarpr::Error
  /// for a scan it cannot describe (no point, or none left after preprocessing). Adds the
  /// time of its stages to `times` when given. Implementations need not be thread-safe: the
  /// recognizer serialises calls.
  virtual std::vector<float> describe(const data::Scan& scan, StageTimes* times = nullptr) = 0;
};

}  // namespace lidarpr::recognition
