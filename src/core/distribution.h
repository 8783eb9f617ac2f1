#pragma once
/// \file
/// Summaries of samples and the two-sample Kolmogorov-Smirnov statistic, for comparing
/// how two datasets are distributed (`lidarpr dataset stats --compare`).

#include <cstddef>
#include <vector>

namespace lidarpr {

/// Mean and population standard deviation of a sample (both 0 for an empty one).
struct MeanStd {
  double mean = 0;
  double std = 0;
};
MeanStd mean_std(const std::vector<float>& values);

/// D = sup_x |F_a(x) - F_b(x)| between the empirical distribution functions of the two
/// samples (as scipy.stats.ks_2samp's statistic): 0 for identical samples, 1 for disjoint
/// ones. Ties are handled by stepping both functions past a shared value together.
/// Throws lidarpr::Error when either sample is empty.
double ks_statistic(std::vector<float> a, std::vector<float> b);

/// At most `limit` values of `values`, taken at evenly spaced indices (all of them when
/// there are no more than `limit`): deterministic subsampling that keeps the distribution.
std::vector<float> evenly_spaced_sample(const std::vector<float>& values, std::size_t limit);

}  // namespace lidarpr
