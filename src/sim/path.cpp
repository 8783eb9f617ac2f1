#include "sim/path.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace lidarpr::sim {

Path::Path(std::vector<Eigen::Vector2d> points, bool closed)
    : points_(std::move(points)), closed_(closed) {
  LIDARPR_CHECK(points_.size() >= 2, "a path needs two points, got {}", points_.size());
  if (closed_) points_.push_back(points_.front());
  s_.assign(points_.size(), 0.0);
  for (std::size_t i = 1; i < points_.size(); ++i)
    s_[i] = s_[i - 1] + (points_[i] - points_[i - 1]).norm();
  LIDARPR_CHECK(length() > 0, "path of zero length");

  Eigen::Vector2d low = points_[0], high = points_[0];
  for (const auto& p : points_) {
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
  grid_origin_ = low - Eigen::Vector2d(kCell, kCell);
  grid_w_ = static_cast<int>((high.x() - grid_origin_.x()) / kCell) + 2;
  grid_h_ = static_cast<int>((high.y() - grid_origin_.y()) / kCell) + 2;
  std::vector<std::vector<std::uint32_t>> cells(static_cast<std::size_t>(grid_w_ * grid_h_));
  for (std::size_t i = 0; i + 1 < points_.size(); ++i) {
    const Eigen::Vector2d a = points_[i].cwiseMin(points_[i + 1]) - grid_origin_;
    const Eigen::Vector2d b = points_[i].cwiseMax(points_[i + 1]) - grid_origin_;
    for (int y = static_cast<int>(a.y() / kCell); y <= static_cast<int>(b.y() / kCell); ++y) {
      for (int x = static_cast<int>(a.x() / kCell); x <= static_cast<int>(b.x() / kCell); ++x) {
        cells[static_cast<std::size_t>(y * grid_w_ + x)].push_back(static_cast<std::uint32_t>(i));
      }
    }
  }
  cell_start_.push_back(0);
  for (const auto& cell : cells) {
    cell_items_.insert(cell_items_.end(), cell.begin(), cell.end());
    cell_start_.push_back(static_cast<std::uint32_t>(cell_items_.size()));
  }
}

double Path::wrap(double s) const {
  if (closed_) {
    s = std::fmod(s, length());
    return s < 0 ? s + length() : s;
  }
  return std::clamp(s, 0.0, length());
}

std::size_t Path::segment_at(double s) const {
  auto it = std::upper_bound(s_.begin(), s_.end(), s);
  std::size_t i = it == s_.begin() ? 0 : static_cast<std::size_t>(it - s_.begin()) - 1;
  return std::min(i, points_.size() - 2);
}

Eigen::Vector2d Path::point(double s) const {
  s = wrap(s);
  const std::size_t i = segment_at(s);
  const double span = s_[i + 1] - s_[i];
  const double f = span > 0 ? (s - s_[i]) / span : 0.0;
  return points_[i] + f * (points_[i + 1] - points_[i]);
}

double Path::heading(double s) const {
  // Central difference over +-1 m smooths the corners of the polyline.
  const Eigen::Vector2d ahead = point(closed_ ? s + 1.0 : std::min(wrap(s) + 1.0, length()));
  const Eigen::Vector2d behind = point(closed_ ? s - 1.0 : std::max(wrap(s) - 1.0, 0.0));
  const Eigen::Vector2d d = ahead - behind;
  return std::atan2(d.y(), d.x());
}

Path::Nearest Path::nearest(const Eigen::Vector2d& xy, double radius) const {
  Nearest best;
  const Eigen::Vector2d rel = xy - grid_origin_;
  const int x0 = std::max(0, static_cast<int>(std::floor((rel.x() - radius) / kCell)));
  const int x1 = std::min(grid_w_ - 1, static_cast<int>(std::floor((rel.x() + radius) / kCell)));
  const int y0 = std::max(0, static_cast<int>(std::floor((rel.y() - radius) / kCell)));
  const int y1 = std::min(grid_h_ - 1, static_cast<int>(std::floor((rel.y() + radius) / kCell)));
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const std::size_t cell = static_cast<std::size_t>(y * grid_w_ + x);
      for (std::uint32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
        const std::size_t i = cell_items_[k];
        const Eigen::Vector2d a = points_[i], ab = points_[i + 1] - points_[i];
        const double len2 = ab.squaredNorm();
        const double f = len2 > 0 ? std::clamp((xy - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
        const Eigen::Vector2d offset = xy - (a + f * ab);
        const double dist = offset.norm();
        if (dist < best.distance) {
          best.distance = dist;
          best.s = s_[i] + f * (s_[i + 1] - s_[i]);
          const double cross = ab.x() * offset.y() - ab.y() * offset.x();
          best.lateral = cross >= 0 ? dist : -dist;
        }
      }
    }
  }
  if (best.distance > radius) best = Nearest{};
  return best;
}

}  // namespace lidarpr::sim
