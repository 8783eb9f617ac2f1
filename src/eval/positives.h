#pragma once
/// \file
/// Ground truth of a retrieval: which database frames are true positives of a query
/// (pose distance < tau, 2-D or 3-D), restricted to the database rows the query may see.

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <memory>
#include <vector>

namespace lidarpr::eval {

/// One true positive of a query: a database row closer than tau.
struct Positive {
  std::size_t row = 0;    ///< Row of the database bank
  double distance_m = 0;  ///< Pose distance to the query [m]
};

/// Positions of the database frames with a spatial index, plus the distance rule.
class PositiveFinder {
 public:
  /// `database_positions` in the world frame [m]; `tau` the positive distance [m].
  PositiveFinder(std::vector<Eigen::Vector3d> database_positions, double tau, bool planar);
  ~PositiveFinder();
  PositiveFinder(const PositiveFinder&) = delete;
  PositiveFinder& operator=(const PositiveFinder&) = delete;

  /// Pose distance between a query position and database row `row` [m].
  double distance(const Eigen::Vector3d& query, std::size_t row) const;
  /// Every database row closer than tau for which `eligible(row)` holds, by row.
  std::vector<Positive> positives(const Eigen::Vector3d& query,
                                  const std::function<bool(std::size_t)>& eligible) const;
  double tau() const { return tau_; }

 private:
  struct Index;
  std::vector<Eigen::Vector3d> positions_;
  double tau_;
  bool planar_;
  std::unique_ptr<Index> index_;
};

/// Distance [m] to the nearest of `positives`; negative when there is none (the query has
/// no revisit in its database).
double nearest_distance(const std::vector<Positive>& positives);

}  // namespace lidarpr::eval
