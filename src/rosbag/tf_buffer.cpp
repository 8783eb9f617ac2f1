#include "rosbag/tf_buffer.h"

#include <fmt/format.h>

#include <algorithm>
#include <set>

#include "core/error.h"

namespace lidarpr::rosbag {

Eigen::Isometry3d interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                              double fraction) {
  const Eigen::Quaterniond qa(a.linear());
  const Eigen::Quaterniond qb(b.linear());
  Eigen::Isometry3d result = Eigen::Isometry3d::Identity();
  result.linear() = qa.slerp(fraction, qb).toRotationMatrix();  // Eigen takes the shorter arc
  result.translation() = (1.0 - fraction) * a.translation() + fraction * b.translation();
  return result;
}

void TransformSeries::add(std::int64_t stamp_ns, const Eigen::Isometry3d& transform) {
  if (!samples_.empty() && stamp_ns <= samples_.back().stamp_ns) sorted_ = false;
  samples_.push_back({stamp_ns, samples_.size(), transform});
}

void TransformSeries::sort() const {
  if (sorted_) return;
  std::sort(samples_.begin(), samples_.end(), [](const Sample& a, const Sample& b) {
    return a.stamp_ns != b.stamp_ns ? a.stamp_ns < b.stamp_ns : a.order < b.order;
  });
  // Of equal stamps keep the last added.
  std::vector<Sample> kept;
  kept.reserve(samples_.size());
  for (const Sample& sample : samples_) {
    if (!kept.empty() && kept.back().stamp_ns == sample.stamp_ns) {
      kept.back() = sample;
    } else {
      kept.push_back(sample);
    }
  }
  samples_ = std::move(kept);
  sorted_ = true;
}

std::int64_t TransformSeries::first() const {
  sort();
  return samples_.front().stamp_ns;
}

std::int64_t TransformSeries::last() const {
  sort();
  return samples_.back().stamp_ns;
}

std::optional<Eigen::Isometry3d> TransformSeries::at(std::int64_t stamp_ns) const {
  sort();
  if (samples_.empty() || stamp_ns < samples_.front().stamp_ns ||
      stamp_ns > samples_.back().stamp_ns) {
    return std::nullopt;
  }
  const auto after = std::lower_bound(
      samples_.begin(), samples_.end(), stamp_ns,
      [](const Sample& sample, std::int64_t stamp) { return sample.stamp_ns < stamp; });
  if (after->stamp_ns == stamp_ns) return after->transform;
  const auto before = after - 1;
  const double fraction = static_cast<double>(stamp_ns - before->stamp_ns) /
                          static_cast<double>(after->stamp_ns - before->stamp_ns);
  return interpolate(before->transform, after->transform, fraction);
}

void TfBuffer::add(const StampedTransform& transform, bool is_static) {
  if (transform.parent.empty() || transform.child.empty()) {
    fail("a transform needs both frames; got parent '{}' and child '{}'", transform.parent,
         transform.child);
  }
  if (transform.parent == transform.child) {
    fail("a transform from frame '{}' to itself is not an edge of a tree", transform.child);
  }
  auto found = edges_.find(transform.child);
  if (found == edges_.end()) {
    // A new edge: its parent may not descend from its child.
    if (has_frame(transform.parent)) {
      for (const auto& ancestor : ancestors(transform.parent)) {
        if (ancestor == transform.child) {
          fail("the transform {} -> {} would make '{}' its own ancestor", transform.parent,
               transform.child, transform.child);
        }
      }
    }
    Edge edge;
    edge.parent = transform.parent;
    edge.is_static = is_static;
    found = edges_.emplace(transform.child, std::move(edge)).first;
    roots_.erase(transform.child);
    if (edges_.find(transform.parent) == edges_.end()) roots_.emplace(transform.parent, 0);
  } else if (found->second.parent != transform.parent) {
    fail("frame '{}' has two parents, '{}' and '{}'; in tf a frame has one", transform.child,
         found->second.parent, transform.parent);
  } else if (found->second.is_static != is_static) {
    fail("the edge {} -> {} comes both from /tf_static and from /tf", transform.parent,
         transform.child);
  }
  Edge& edge = found->second;
  if (is_static) {
    edge.static_transform = transform.transform;
  } else {
    edge.series.add(transform.stamp_ns, transform.transform);
  }
}

bool TfBuffer::has_frame(std::string_view frame) const {
  return edges_.find(frame) != edges_.end() || roots_.find(frame) != roots_.end();
}

std::vector<std::string> TfBuffer::frames() const {
  std::set<std::string> names;
  for (const auto& [child, edge] : edges_) {
    names.insert(child);
    names.insert(edge.parent);
  }
  return {names.begin(), names.end()};
}

std::vector<std::string> TfBuffer::ancestors(const std::string& frame) const {
  std::vector<std::string> chain{frame};
  for (auto found = edges_.find(frame); found != edges_.end();
       found = edges_.find(found->second.parent)) {
    chain.push_back(found->second.parent);
  }
  return chain;
}

std::string TfBuffer::root_of(std::string_view frame) const {
  return ancestors(std::string(frame)).back();
}

std::optional<Eigen::Isometry3d> TfBuffer::edge_at(const std::string& child,
                                                   std::int64_t stamp_ns) const {
  const Edge& edge = edges_.find(child)->second;
  if (edge.is_static) return edge.static_transform;
  return edge.series.at(stamp_ns);
}

std::optional<Eigen::Isometry3d> TfBuffer::lookup(std::string_view target, std::string_view source,
                                                  std::int64_t stamp_ns) const {
  for (const std::string_view frame : {target, source}) {
    if (!has_frame(frame)) {
      const auto known = frames();
      fail("no transform reaches frame '{}'; the recording's tf frames: {}", frame,
           known.empty() ? std::string("none") : fmt::format("{}", fmt::join(known, ", ")));
    }
  }
  const auto up_from_source = ancestors(std::string(source));
  const auto up_from_target = ancestors(std::string(target));
  if (up_from_source.back() != up_from_target.back()) {
    fail("frames '{}' and '{}' are in different tf trees (rooted at '{}' and '{}')", target, source,
         up_from_target.back(), up_from_source.back());
  }
  // The nearest common ancestor: walk both chains down from the shared root.
  std::size_t shared = 0;
  while (shared < up_from_source.size() && shared < up_from_target.size() &&
         up_from_source[up_from_source.size() - 1 - shared] ==
             up_from_target[up_from_target.size() - 1 - shared]) {
    ++shared;
  }
  // T_ancestor_source = product of the edges from the ancestor down to the source.
  Eigen::Isometry3d ancestor_source = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i + shared < up_from_source.size(); ++i) {
    const auto edge = edge_at(up_from_source[i], stamp_ns);
    if (!edge) return std::nullopt;
    ancestor_source = *edge * ancestor_source;
  }
  Eigen::Isometry3d ancestor_target = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i + shared < up_from_target.size(); ++i) {
    const auto edge = edge_at(up_from_target[i], stamp_ns);
    if (!edge) return std::nullopt;
    ancestor_target = *edge * ancestor_target;
  }
  return ancestor_target.inverse() * ancestor_source;
}

}  // namespace lidarpr::rosbag
