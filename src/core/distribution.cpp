#include "core/distribution.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace lidarpr {

MeanStd mean_std(const std::vector<float>& values) {
  if (values.empty()) return {};
  double sum = 0;
  for (const float v : values) sum += v;
  const double mean = sum / static_cast<double>(values.size());
  double squares = 0;
  for (const float v : values) squares += (v - mean) * (v - mean);
  return {mean, std::sqrt(squares / static_cast<double>(values.size()))};
}

double ks_statistic(std::vector<float> a, std::vector<float> b) {
  if (a.empty() || b.empty()) {
    fail("Kolmogorov-Smirnov statistic: both samples need values, got {} and {}", a.size(),
         b.size());
  }
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  const double na = static_cast<double>(a.size()), nb = static_cast<double>(b.size());
  std::size_t i = 0, j = 0;
  double d = 0;
  while (i < a.size() && j < b.size()) {
    const float x = std::min(a[i], b[j]);
    while (i < a.size() && a[i] == x) ++i;
    while (j < b.size() && b[j] == x) ++j;
    d = std::max(d, std::abs(static_cast<double>(i) / na - static_cast<double>(j) / nb));
  }
  return d;  // once one sample is used up the gap only shrinks towards 0
}

std::vector<float> evenly_spaced_sample(const std::vector<float>& values, std::size_t limit) {
  if (values.size() <= limit) return values;
  std::vector<float> out;
  out.reserve(limit);
  for (std::size_t k = 0; k < limit; ++k) out.push_back(values[k * values.size() / limit]);
  return out;
}

}  // namespace lidarpr
