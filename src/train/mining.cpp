#include "train/mining.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/error.h"

namespace lidarpr::train {

namespace {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr std::size_t kAnchorBlock = 256;

}  // namespace

double descriptor_distance(const float* a, const float* b, std::size_t dim) {
  double sum = 0.0;
  for (std::size_t j = 0; j < dim; ++j) {
    const double d = static_cast<double>(a[j]) - static_cast<double>(b[j]);
    sum += d * d;
  }
  return std::sqrt(sum);
}

bool mining_due(const MiningConfig& config, int epoch) {
  if (!config.enabled || epoch < config.first_epoch) return false;
  return (epoch - config.first_epoch) % config.every == 0;
}

bool violates_margin(const Tuple& tuple, const MatrixView& bank, double margin) {
  const double d_pos =
      descriptor_distance(bank.row(tuple.anchor), bank.row(tuple.positive), bank.dim);
  double d_neg = std::numeric_limits<double>::infinity();
  for (std::size_t n : tuple.negatives) {
    d_neg = std::min(d_neg, descriptor_distance(bank.row(tuple.anchor), bank.row(n), bank.dim));
  }
  return d_pos + margin > d_neg;
}

MiningState mine_tuples(const TupleSampler& sampler, const MatrixView& bank,
                        const MiningConfig& config, double margin, int epoch, const Rng& rng) {
  if (bank.rows != sampler.pool_size()) {
    fail("descriptor bank has {} rows but the training pool {} frames", bank.rows,
         sampler.pool_size());
  }
  const auto& anchors = sampler.anchors();
  const std::size_t k = static_cast<std::size_t>(sampler.config().negatives);
  const std::size_t k_random = std::min<std::size_t>(
      k, static_cast<std::size_t>(std::lround(config.random_fraction * static_cast<double>(k))));
  const std::size_t k_hard = k - k_random;

  MiningState state;
  state.epoch = epoch;
  state.tuples.resize(anchors.size());
  const Eigen::Map<const RowMatrix> all(bank.data, static_cast<Eigen::Index>(bank.rows),
                                        static_cast<Eigen::Index>(bank.dim));
  const Eigen::VectorXf norms = all.rowwise().squaredNorm();
  RowMatrix block;
  for (std::size_t begin = 0; begin < anchors.size(); begin += kAnchorBlock) {
    const std::size_t end = std::min(anchors.size(), begin + kAnchorBlock);
    RowMatrix queries(static_cast<Eigen::Index>(end - begin), all.cols());
    for (std::size_t a = begin; a < end; ++a) {
      queries.row(static_cast<Eigen::Index>(a - begin)) =
          all.row(static_cast<Eigen::Index>(anchors[a]));
    }
    // Squared distances |q|^2 + |x|^2 - 2 q.x for the whole block in one product.
    block.noalias() = queries * all.transpose();
#pragma omp parallel for schedule(dynamic, 8)
    for (std::ptrdiff_t local = 0; local < static_cast<std::ptrdiff_t>(end - begin); ++local) {
      const std::size_t slot = begin + static_cast<std::size_t>(local);
      const std::size_t anchor = anchors[slot];
      const auto row = block.row(local);
      std::vector<float> d2(bank.rows);
      for (std::size_t j = 0; j < bank.rows; ++j) {
        d2[j] = std::max(0.0f, norms[static_cast<Eigen::Index>(anchor)] +
                                   norms[static_cast<Eigen::Index>(j)] -
                                   2.0f * row[static_cast<Eigen::Index>(j)]);
      }
      Rng anchor_rng = rng.derive(static_cast<std::uint64_t>(anchor));
      Tuple tuple;
      tuple.anchor = anchor;
      const auto& positives = sampler.positives(anchor);
      if (config.positive == PositiveChoice::kNearest) {
        tuple.positive =
            *std::min_element(positives.begin(), positives.end(),
                              [&](std::size_t x, std::size_t y) { return d2[x] < d2[y]; });
      } else {
        tuple.positive = sampler.random_positive(anchor, anchor_rng);
      }
      std::vector<std::size_t> candidates;
      candidates.reserve(sampler.negative_count(anchor));
      for (std::size_t j = 0; j < bank.rows; ++j) {
        if (sampler.is_negative(anchor, j)) candidates.push_back(j);
      }
      const auto closer = [&](std::size_t x, std::size_t y) {
        return d2[x] < d2[y] || (d2[x] == d2[y] && x < y);
      };
      if (config.negative == NegativeChoice::kSemiHard) {
        // Those farther than the positive first, nearest first; then the ones below it,
        // nearest to the positive's distance first.
        const float d_pos = d2[tuple.positive];
        const auto below = std::partition(candidates.begin(), candidates.end(),
                                          [&](std::size_t j) { return d2[j] > d_pos; });
        const auto above_count = static_cast<std::size_t>(below - candidates.begin());
        const auto take_above = std::min(k_hard, above_count);
        std::partial_sort(candidates.begin(),
                          candidates.begin() + static_cast<std::ptrdiff_t>(take_above), below,
                          closer);
        const auto take_below = k_hard - take_above;
        std::partial_sort(below, below + static_cast<std::ptrdiff_t>(take_below), candidates.end(),
                          [&](std::size_t x, std::size_t y) { return closer(y, x); });
        tuple.negatives.assign(candidates.begin(),
                               candidates.begin() + static_cast<std::ptrdiff_t>(take_above));
        tuple.negatives.insert(tuple.negatives.end(), below,
                               below + static_cast<std::ptrdiff_t>(take_below));
      } else {
        std::partial_sort(candidates.begin(),
                          candidates.begin() + static_cast<std::ptrdiff_t>(k_hard),
                          candidates.end(), closer);
        tuple.negatives.assign(candidates.begin(),
                               candidates.begin() + static_cast<std::ptrdiff_t>(k_hard));
      }
      if (k_random > 0) {
        const auto extra = sampler.random_negatives(anchor, k_random, anchor_rng, tuple.negatives);
        tuple.negatives.insert(tuple.negatives.end(), extra.begin(), extra.end());
      }
      state.tuples[slot] = std::move(tuple);
    }
  }
  for (const auto& tuple : state.tuples) {
    if (violates_margin(tuple, bank, margin)) ++state.violating;
  }
  return state;
}

}  // namespace lidarpr::train
