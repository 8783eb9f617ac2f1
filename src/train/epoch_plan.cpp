#include "train/epoch_plan.h"

#include <algorithm>
#include <numeric>

#include "core/error.h"

namespace lidarpr::train {

std::pair<std::size_t, std::size_t> EpochPlan::step_range(std::size_t step,
                                                          std::size_t batch_tuples) const {
  const std::size_t first = step * batch_tuples;
  LIDARPR_CHECK(first < tuples.size(), "step {} beyond the epoch's {} tuples", step, tuples.size());
  return {first, std::min(tuples.size(), first + batch_tuples)};
}

std::vector<ImageRequest> EpochPlan::step_images(std::size_t step, std::size_t batch_tuples) const {
  const auto [first, last] = step_range(step, batch_tuples);
  std::vector<ImageRequest> images;
  for (std::size_t t = first; t < last; ++t) {
    const Tuple& tuple = tuples[t];
    const auto request = [&](std::size_t frame, std::size_t i) {
      ImageRequest r{frame, yaw_rad[t][i], {}};
      if (!point_seed.empty() && point_seed[t][i] != 0)
        r.points = {point_dropout, point_jitter_m, point_seed[t][i]};
      return r;
    };
    images.push_back(request(tuple.anchor, 0));
    images.push_back(request(tuple.positive, 1));
    for (std::size_t i = 0; i < tuple.negatives.size(); ++i)
      images.push_back(request(tuple.negatives[i], 2 + i));
  }
  return images;
}

EpochPlan plan_epoch(const TupleSampler& sampler, const MiningState& mined,
                     const AugmentConfig& augment, int epoch, Rng& rng) {
  EpochPlan plan;
  plan.epoch = epoch;
  plan.point_dropout = augment.point_dropout;
  plan.point_jitter_m = augment.point_jitter_m;
  const bool perturb = augment.point_dropout > 0.0 || augment.point_jitter_m > 0.0;
  const auto& anchors = sampler.anchors();
  std::vector<std::size_t> order(anchors.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  rng.shuffle(order);
  if (!mined.empty()) {
    LIDARPR_CHECK(mined.tuples.size() == anchors.size(), "{} mined tuples for {} anchors",
                  mined.tuples.size(), anchors.size());
  }
  for (std::size_t slot : order) {
    plan.tuples.push_back(mined.empty() ? sampler.random_tuple(anchors[slot], rng)
                                        : mined.tuples[slot]);
    std::vector<double> yaw(2 + plan.tuples.back().negatives.size(), 0.0);
    if (augment.rotation) {
      const std::size_t rotated = augment.rotate_all ? yaw.size() : 1;
      for (std::size_t i = 0; i < rotated; ++i) {
        yaw[i] = rng.uniform(augment.rotation_min_rad, augment.rotation_max_rad);
      }
    }
    if (perturb) {
      std::vector<std::uint64_t> seeds(yaw.size(), 0);
      const std::size_t perturbed = augment.rotate_all ? seeds.size() : 1;
      for (std::size_t i = 0; i < perturbed; ++i)
        seeds[i] = rng.next_u64() | 1u;  // never 0 (= none)
      plan.point_seed.push_back(std::move(seeds));
    }
    plan.yaw_rad.push_back(std::move(yaw));
  }
  return plan;
}

}  // namespace lidarpr::train
