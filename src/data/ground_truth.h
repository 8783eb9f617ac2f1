#pragma once
/// \file
/// Ground-truth revisits: which database frames show the place of a query frame (its
/// positives), under RevisitCriteria (distance below tau, 2-D or 3-D, temporal exclusion
/// within one sequence). A KD-tree over positions keeps a 30k-frame sequence well under a
/// second (docs/benchmarks.md (section data)).

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "data/revisit_criteria.h"

namespace lidarpr::data {

/// The frames of one side of a comparison (queries or database): parallel arrays.
struct FrameSet {
  std::vector<Eigen::Vector3d> positions;  ///< Sensor positions in the world frame [m]
  std::vector<double> times;               ///< Timestamps [s]
  std::vector<std::int64_t> frame_ids;     ///< Frame ids (FrameInfo::frame_id)
  /// Unit forward (+x) axis of each sensor in the world frame, where the poses give it
  /// (frame_set_of); empty when unknown. Only heading-aware positives need it.
  std::vector<Eigen::Vector3d> headings;

  std::size_t size() const { return positions.size(); }
};

/// A spatial index over positions (nanoflann KD-tree). With `planar`, distances use x and
/// y only. Read-only after construction: queries are thread-safe.
class PositionIndex {
 public:
  PositionIndex(std::vector<Eigen::Vector3d> positions, bool planar);
  ~PositionIndex();
  PositionIndex(PositionIndex&&) noexcept;
  PositionIndex& operator=(PositionIndex&&) noexcept;

  /// Indices of positions strictly closer than `radius` [m] to `query`, ascending.
  std::vector<std::size_t> within(const Eigen::Vector3d& query, double radius) const;
  /// The nearest position and its distance [m]; nothing when the index is empty.
  std::optional<std::pair<std::size_t, double>> nearest(const Eigen::Vector3d& query) const;

  std::size_t size() const;
  bool planar() const;

  struct Impl;  ///< nanoflann state (kept out of this header)

 private:
  friend std::vector<std::vector<std::size_t>> find_positives(const FrameSet&, const FrameSet&,
                                                              const RevisitCriteria&, bool);
  std::unique_ptr<Impl> impl_;
};

/// Positives of each query among the database frames: database frames closer than
/// `criteria.distance_m` (2-D when `criteria.planar`). When `same_sequence` (queries and
/// database come from one sequence), a database frame is also excluded when its frame id
/// equals the query's or differs by at most `exclude_frames`, or when its time differs by
/// at most `exclude_seconds` (if > 0). Result[q] lists database indices, ascending.
/// Throws lidarpr::Error when the parallel arrays of a set differ in length.
std::vector<std::vector<std::size_t>> find_positives(const FrameSet& queries,
                                                     const FrameSet& database,
                                                     const RevisitCriteria& criteria,
                                                     bool same_sequence);

/// The same with the arrays spelled out.
std::vector<std::vector<std::size_t>> find_positives(
    const std::vector<Eigen::Vector3d>& query_positions, const std::vector<double>& query_times,
    const std::vector<std::int64_t>& query_frame_ids,
    const std::vector<Eigen::Vector3d>& database_positions,
    const std::vector<double>& database_times, const std::vector<std::int64_t>& database_frame_ids,
    const RevisitCriteria& criteria, bool same_sequence);

/// Number of queries with at least one positive.
std::size_t count_with_positives(const std::vector<std::vector<std::size_t>>& positives);

}  // namespace lidarpr::data
