#include "model/kmeans.h"

#include <torch/torch.h>

#include <vector>

#include "core/error.h"

namespace lidarpr::model {

namespace {

/// Squared distances [N, K] between points [N, D] and centroids [K, D].
at::Tensor squared_distances(const at::Tensor& points, const at::Tensor& centroids) {
  auto d = points.pow(2).sum(1, true) - 2.0 * torch::matmul(points, centroids.t()) +
           centroids.pow(2).sum(1).unsqueeze(0);
  return d.clamp_min(0.0);
}

}  // namespace

at::Tensor nearest_centroid(const at::Tensor& points, const at::Tensor& centroids) {
  return squared_distances(points, centroids).argmin(1);
}

at::Tensor kmeans(const at::Tensor& input, int k, int iterations, Rng& rng) {
  if (input.dim() != 2) fail("k-means needs points [N, D], got {} dimensions", input.dim());
  const std::int64_t n = input.size(0);
  if (k <= 0) fail("k-means needs k >= 1, got {}", k);
  if (n < k) {
    fail(
        "k-means needs at least as many points as clusters: got {} points for {} clusters "
        "(use more images or more samples per image)",
        n, k);
  }
  torch::NoGradGuard no_grad;
  const auto points = input.detach().to(torch::kFloat32).contiguous();

  // k-means++ seeding (Arthur & Vassilvitskii 2007): each new centre is drawn with
  // probability proportional to the squared distance to the nearest chosen one.
  std::vector<std::int64_t> chosen{
      static_cast<std::int64_t>(rng.uniform_index(static_cast<std::uint64_t>(n)))};
  auto nearest = squared_distances(points, points.index({chosen[0]}).unsqueeze(0)).squeeze(1);
  while (static_cast<int>(chosen.size()) < k) {
    const auto weights = nearest.to(torch::kCPU, torch::kFloat64).contiguous();
    const double* w = weights.data_ptr<double>();
    double total = 0.0;
    for (std::int64_t i = 0; i < n; ++i) total += w[i];
    std::int64_t pick = n - 1;
    if (total > 0.0) {
      double target = rng.uniform() * total;
      for (std::int64_t i = 0; i < n; ++i) {
        target -= w[i];
        if (target < 0.0) {
          pick = i;
          break;
        }
      }
    } else {
      pick = static_cast<std::int64_t>(
          rng.uniform_index(static_cast<std::uint64_t>(n)));  // all points equal
    }
    chosen.push_back(pick);
    nearest = torch::minimum(
        nearest, squared_distances(points, points.index({pick}).unsqueeze(0)).squeeze(1));
  }
  auto centroids = points.index({torch::tensor(chosen, torch::kLong).to(points.device())}).clone();

  for (int iteration = 0; iteration < iterations; ++iteration) {
    const auto distances = squared_distances(points, centroids);
    const auto assignment = distances.argmin(1);
    auto sums = torch::zeros_like(centroids).index_add_(0, assignment, points);
    auto counts = torch::zeros({k}, points.options())
                      .index_add_(0, assignment, torch::ones({n}, points.options()));
    const auto empty = (counts == 0).to(torch::kCPU);
    auto updated = sums / counts.clamp_min(1.0).unsqueeze(1);
    if (empty.any().item<bool>()) {
      // Re-seed each empty cluster with the point worst served by its current centroid.
      auto own = distances.gather(1, assignment.unsqueeze(1)).squeeze(1).clone();
      const auto* is_empty = empty.data_ptr<bool>();
      for (int c = 0; c < k; ++c) {
        if (!is_empty[c]) continue;
        const auto far = own.argmax().item<std::int64_t>();
        updated.index_put_({c}, points.index({far}));
        own.index_put_({far}, -1.0);
      }
    }
    const bool converged = torch::equal(updated, centroids);
    centroids = updated;
    if (converged) break;
  }
  return centroids;
}

}  // namespace lidarpr::model
