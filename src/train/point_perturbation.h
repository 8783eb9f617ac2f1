#pragma once
/// \file
/// Point dropout and jitter of a scan (train.augment.point_dropout / point_jitter_m), the
/// augmentation that happens before projection, so that every projection sees a plausible
/// sparser or noisier scan instead of damaged pixels. Torch-free.

#include "data/scan.h"
#include "train/frame_source.h"

namespace lidarpr::train {

/// `scan` with each point dropped with probability points.dropout and each coordinate of
/// the kept ones moved by N(0, points.jitter_m^2); rings and times stay aligned with their
/// points. The draws come from points.seed alone: the same seed gives the same scan.
data::Scan perturb_points(const data::Scan& scan, const PointPerturbation& points);

}  // namespace lidarpr::train
