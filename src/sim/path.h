#pragma once
/// \file
/// A 2-D polyline in the world's xy plane (the road centre line the world is built along,
/// or the drive of a session) with arc length, heading and a grid index for
/// nearest-distance queries.

#include <Eigen/Core>
#include <limits>
#include <vector>

namespace lidarpr::sim {

class Path {
 public:
  Path() = default;
  /// `points` at least two, consecutive points distinct; `closed` joins last to first.
  Path(std::vector<Eigen::Vector2d> points, bool closed);

  double length() const { return s_.empty() ? 0.0 : s_.back(); }
  bool closed() const { return closed_; }
  const std::vector<Eigen::Vector2d>& points() const { return points_; }

  /// Point at arc length s (wrapped for closed paths, clamped for open ones) [m].
  Eigen::Vector2d point(double s) const;
  /// Heading (direction of travel, rad from +x) at arc length s.
  double heading(double s) const;

  struct Nearest {
    double distance = std::numeric_limits<double>::infinity();  ///< [m]
    double s = 0;                                               ///< Arc length of the closest point
    double lateral = 0;  ///< Signed offset, positive to the left of travel [m]
  };
  /// The closest point of the path, searched only within `radius` [m] (<= grid cell).
  Nearest nearest(const Eigen::Vector2d& xy, double radius) const;

 private:
  std::size_t segment_at(double s) const;
  double wrap(double s) const;

  std::vector<Eigen::Vector2d> points_;  // closed paths repeat the first point at the end
  std::vector<double> s_;
  bool closed_ = false;
  // Grid over segments: cell size kCell, CSR lists.
  static constexpr double kCell = 12.0;
  Eigen::Vector2d grid_origin_ = Eigen::Vector2d::Zero();
  int grid_w_ = 0, grid_h_ = 0;
  std::vector<std::uint32_t> cell_start_, cell_items_;
};

}  // namespace lidarpr::sim
