#pragma once
/// \file
/// Poses over time, as tf2 keeps them: a TransformSeries is one edge's samples,
/// interpolated between the two around a time (linear in translation, slerp in rotation)
/// and never extrapolated; a TfBuffer is the tree of frames (each frame has one parent)
/// whose edges are series or static transforms (/tf_static), looked up along the chain
/// between two frames.

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rosbag/ros_messages.h"

namespace lidarpr::rosbag {

/// Rigid transform between `a` (fraction 0) and `b` (fraction 1): translation linear,
/// rotation by spherical linear interpolation along the shorter arc.
Eigen::Isometry3d interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                              double fraction);

class TransformSeries {
 public:
  /// Adds a sample; a later sample at the same stamp replaces the earlier (as tf2 does).
  void add(std::int64_t stamp_ns, const Eigen::Isometry3d& transform);
  /// The transform at `stamp_ns`: a sample's own, or interpolated between the samples
  /// before and after it; nullopt outside [first(), last()].
  std::optional<Eigen::Isometry3d> at(std::int64_t stamp_ns) const;
  bool empty() const { return samples_.empty(); }
  std::size_t size() const { return samples_.size(); }
  std::int64_t first() const;  ///< stamp of the earliest sample; needs !empty()
  std::int64_t last() const;   ///< stamp of the latest sample; needs !empty()

 private:
  void sort() const;
  struct Sample {
    std::int64_t stamp_ns;
    std::size_t order;  ///< insertion order: the later of equal stamps wins
    Eigen::Isometry3d transform;
  };
  mutable std::vector<Sample> samples_;
  mutable bool sorted_ = true;
};

class TfBuffer {
 public:
  /// Adds `transform` (T_parent_child) as a sample of the edge parent -> child, or, when
  /// `is_static`, as the edge's transform at all times. Throws lidarpr::Error when the
  /// child already has another parent (a frame has one parent in tf), when a frame would
  /// become its own ancestor, or when an edge is both static and dynamic.
  void add(const StampedTransform& transform, bool is_static);

  bool has_frame(std::string_view frame) const;
  /// Every frame named by an edge, sorted.
  std::vector<std::string> frames() const;
  /// The top of `frame`'s tree (`frame` itself when it has no parent).
  std::string root_of(std::string_view frame) const;

  /// T_target_source at `stamp_ns` through the chain of edges between the two frames;
  /// nullopt when a dynamic edge on it has no samples around `stamp_ns`. Throws
  /// lidarpr::Error naming both frames when either is unknown or they are in different
  /// trees.
  std::optional<Eigen::Isometry3d> lookup(std::string_view target, std::string_view source,
                                          std::int64_t stamp_ns) const;

 private:
  struct Edge {
    std::string parent;
    bool is_static = false;
    Eigen::Isometry3d static_transform = Eigen::Isometry3d::Identity();
    TransformSeries series;
  };
  /// From `frame` up to its root: the frames in order, `frame` first.
  std::vector<std::string> ancestors(const std::string& frame) const;
  /// T_parent_child of the edge above `child` at `stamp_ns`.
  std::optional<Eigen::Isometry3d> edge_at(const std::string& child, std::int64_t stamp_ns) const;

  std::map<std::string, Edge, std::less<>> edges_;  ///< by child frame
  std::map<std::string, int, std::less<>> roots_;   ///< frames only ever seen as parents
};

}  // namespace lidarpr::rosbag
