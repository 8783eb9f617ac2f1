#include "eval/positives.h"

#include <algorithm>

#include "data/ground_truth.h"

namespace lidarpr::eval {

struct PositiveFinder::Index {
  data::PositionIndex positions;
};

PositiveFinder::PositiveFinder(std::vector<Eigen::Vector3d> database_positions, double tau,
                               bool planar)
    : positions_(std::move(database_positions)),
      tau_(tau),
      planar_(planar),
      index_(std::make_unique<Index>(Index{data::PositionIndex(positions_, planar)})) {}

PositiveFinder::~PositiveFinder() = default;

double PositiveFinder::distance(const Eigen::Vector3d& query, std::size_t row) const {
  Eigen::Vector3d delta = positions_[row] - query;
  if (planar_) delta.z() = 0.0;
  return delta.norm();
}

std::vector<Positive> PositiveFinder::positives(
    const Eigen::Vector3d& query, const std::function<bool(std::size_t)>& eligible) const {
  std::vector<Positive> found;
  for (std::size_t row : index_->positions.within(query, tau_)) {
    const double d = distance(query, row);
    // The index's radius test may be inclusive; a positive is strictly closer than tau.
    if (d < tau_ && eligible(row)) found.push_back({row, d});
  }
  std::sort(found.begin(), found.end(),
            [](const Positive& a, const Positive& b) { return a.row < b.row; });
  return found;
}

double nearest_distance(const std::vector<Positive>& positives) {
  double best = -1.0;
  for (const Positive& p : positives) {
    if (best < 0.0 || p.distance_m < best) best = p.distance_m;
  }
  return best;
}

}  // namespace lidarpr::eval
