#pragma once
/// \file
/// Deterministic k-means (k-means++ seeding, then Lloyd iterations), used to initialise the
/// NetVLAD clusters from backbone features as the NetVLAD paper does (Arandjelovic et al.
/// 2016, Sec. 3) rather than at random.

#include <ATen/core/Tensor.h>

#include "core/rng.h"

namespace lidarpr::model {

/// points: [N, D] float32 (any device), N >= k. Returns the centroids [k, D] float32 on the
/// points' device. Seeding draws from `rng` only, so a seed gives the same centroids.
/// An emptied cluster is re-seeded with the point farthest from its centroid.
at::Tensor kmeans(const at::Tensor& points, int k, int iterations, Rng& rng);

/// Index of the nearest centroid of each point: [N] int64.
at::Tensor nearest_centroid(const at::Tensor& points, const at::Tensor& centroids);

}  // namespace lidarpr::model
