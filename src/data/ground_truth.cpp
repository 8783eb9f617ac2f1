#include "data/ground_truth.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <nanoflann.hpp>

#include "core/error.h"

namespace lidarpr::data {
namespace {

struct PointsAdaptor {
  const std::vector<Eigen::Vector3d>* points;
  std::size_t kdtree_get_point_count() const { return points->size(); }
  double kdtree_get_pt(std::size_t index, std::size_t dim) const {
    return (*points)[index][static_cast<Eigen::Index>(dim)];
  }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using Tree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointsAdaptor>,
                                        PointsAdaptor, -1, std::size_t>;

void check_set(const FrameSet& set, const char* name) {
  if (set.times.size() != set.positions.size() || set.frame_ids.size() != set.positions.size()) {
    fail("{} frame set is inconsistent: {} positions, {} times, {} frame ids", name,
         set.positions.size(), set.times.size(), set.frame_ids.size());
  }
  for (std::size_t i = 0; i < set.positions.size(); ++i) {
    if (!set.positions[i].allFinite()) {
      fail("{} frame {} (id {}) has a non-finite position", name, i, set.frame_ids[i]);
    }
  }
}

}  // namespace

struct PositionIndex::Impl {
  std::vector<Eigen::Vector3d> points;  // z zeroed when planar
  bool planar;
  PointsAdaptor adaptor;
  std::unique_ptr<Tree> tree;

  Eigen::Vector3d key(const Eigen::Vector3d& p) const {
    return planar ? Eigen::Vector3d(p.x(), p.y(), 0.0) : p;
  }
};

PositionIndex::PositionIndex(std::vector<Eigen::Vector3d> positions, bool planar)
    : impl_(std::make_unique<Impl>()) {
  impl_->planar = planar;
  impl_->points = std::move(positions);
  for (auto& p : impl_->points) p = impl_->key(p);
  impl_->adaptor.points = &impl_->points;
  const int dims = planar ? 2 : 3;
  impl_->tree =
      std::make_unique<Tree>(dims, impl_->adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  impl_->tree->buildIndex();
}

PositionIndex::~PositionIndex() = default;
PositionIndex::PositionIndex(PositionIndex&&) noexcept = default;
PositionIndex& PositionIndex::operator=(PositionIndex&&) noexcept = default;

std::size_t PositionIndex::size() const {
  return impl_->points.size();
}
bool PositionIndex::planar() const {
  return impl_->planar;
}

namespace {

/// Indices strictly within `radius` of `query`, ascending; `scratch` is reused between calls.
std::vector<std::size_t> search(const PositionIndex::Impl& impl, const Eigen::Vector3d& query,
                                double radius,
                                std::vector<std::pair<std::size_t, double>>& scratch) {
  std::vector<std::size_t> out;
  if (impl.points.empty() || !(radius > 0)) return out;
  const Eigen::Vector3d q = impl.key(query);
  nanoflann::SearchParams params;
  params.sorted = false;
  impl.tree->radiusSearch(q.data(), radius * radius, scratch, params);
  out.reserve(scratch.size());
  for (const auto& [index, d2] : scratch) out.push_back(index);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

std::vector<std::size_t> PositionIndex::within(const Eigen::Vector3d& query, double radius) const {
  std::vector<std::pair<std::size_t, double>> scratch;
  return search(*impl_, query, radius, scratch);
}

std::optional<std::pair<std::size_t, double>> PositionIndex::nearest(
    const Eigen::Vector3d& query) const {
  if (impl_->points.empty()) return std::nullopt;
  const Eigen::Vector3d q = impl_->key(query);
  std::size_t index = 0;
  double d2 = 0;
  impl_->tree->knnSearch(q.data(), 1, &index, &d2);
  return std::make_pair(index, std::sqrt(d2));
}

std::vector<std::vector<std::size_t>> find_positives(const FrameSet& queries,
                                                     const FrameSet& database,
                                                     const RevisitCriteria& criteria,
                                                     bool same_sequence) {
  check_set(queries, "query");
  check_set(database, "database");
  if (!(criteria.distance_m > 0))
    fail("revisit distance must be > 0 m, got {}", criteria.distance_m);
  const PositionIndex index(database.positions, criteria.planar);
  std::vector<std::vector<std::size_t>> positives(queries.size());
  // Queries are independent (each writes its own slot): parallel and still deterministic.
#pragma omp parallel
  {
    std::vector<std::pair<std::size_t, double>> scratch;
#pragma omp for schedule(dynamic, 256)
    for (std::size_t q = 0; q < queries.size(); ++q) {
      auto found = search(*index.impl_, queries.positions[q], criteria.distance_m, scratch);
      if (same_sequence) {
        const std::int64_t id = queries.frame_ids[q];
        const double t = queries.times[q];
        found.erase(
            std::remove_if(found.begin(), found.end(),
                           [&](std::size_t d) {
                             const std::int64_t gap = std::llabs(database.frame_ids[d] - id);
                             if (gap <= criteria.exclude_frames) return true;
                             return criteria.exclude_seconds > 0 &&
                                    std::abs(database.times[d] - t) <= criteria.exclude_seconds;
                           }),
            found.end());
      }
      positives[q] = std::move(found);
    }
  }
  return positives;
}

std::vector<std::vector<std::size_t>> find_positives(
    const std::vector<Eigen::Vector3d>& query_positions, const std::vector<double>& query_times,
    const std::vector<std::int64_t>& query_frame_ids,
    const std::vector<Eigen::Vector3d>& database_positions,
    const std::vector<double>& database_times, const std::vector<std::int64_t>& database_frame_ids,
    const RevisitCriteria& criteria, bool same_sequence) {
  return find_positives(FrameSet{query_positions, query_times, query_frame_ids, {}},
                        FrameSet{database_positions, database_times, database_frame_ids, {}},
                        criteria, same_sequence);
}

std::size_t count_with_positives(const std::vector<std::vector<std::size_t>>& positives) {
  return static_cast<std::size_t>(
      std::count_if(positives.begin(), positives.end(), [](const auto& p) { return !p.empty(); }));
}

}  // namespace lidarpr::data
