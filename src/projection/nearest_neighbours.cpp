#include "projection/nearest_neighbours.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include "core/error.h"

namespace lidarpr::projection {
namespace {

/// A box's squared distance is compared with a squared point distance computed in another
/// order of operations (and, where the compiler contracts to FMA, another rounding): the
/// box is skipped only when it is farther by more than this relative margin.
constexpr float kPruneSlack = 1.0f + 1e-5f;
/// The same margin on a bound derived from another point's neighbourhood (a square root,
/// a sum and a square away from the distances it bounds).
constexpr float kBoundSlack = 1.0f + 1e-4f;

/// Four floats in one SIMD register (GCC/Clang vector extension; as in curvature.cpp).
using Float4 = float __attribute__((vector_size(16)));
constexpr std::size_t kLanes = 4;

/// An axis-aligned box, x, y, z in the first three lanes (the fourth 0 in both corners).
struct Box {
  Float4 lo = {0, 0, 0, 0}, hi = {0, 0, 0, 0};
};

/// The squared length of the gaps per axis, each the larger of `below` and `above` when
/// positive (0 where the intervals overlap), the three axes at once.
float squared_gap(Float4 below, Float4 above) {
  const Float4 zero = {0, 0, 0, 0};
  Float4 gap = below > above ? below : above;
  gap = gap > zero ? gap : zero;
  const Float4 squares = gap * gap;
  return (squares[0] + squares[1]) + squares[2];
}

/// Squared distance from `point` (x, y, z, 0) to the box (0 inside).
float box_distance2(const Box& box, Float4 point) {
  return squared_gap(box.lo - point, point - box.hi);
}

/// Squared distance between two boxes (0 when they touch or overlap).
float box_box_distance2(const Box& a, const Box& b) {
  return squared_gap(a.lo - b.hi, b.lo - a.hi);
}

/// A point's candidate neighbours: squared distances and tree positions side by side, the
/// distances padded with +inf to whole lane blocks for the counting loop.
class Candidates {
 public:
  explicit Candidates(std::size_t capacity)
      : d2_(capacity + kLanes),
        spare_d2_(capacity + kLanes),
        position_(capacity + kLanes),
        spare_position_(capacity + kLanes),
        boundary_(capacity) {}

  std::size_t size() const { return held_; }
  void clear() { held_ = 0; }
  const std::uint32_t* positions() const { return position_.data(); }
  /// The largest squared distance held (0 when none).
  float farthest2() const {
    return held_ == 0
               ? 0.0f
               : *std::max_element(d2_.begin(), d2_.begin() + static_cast<std::ptrdiff_t>(held_));
  }

  /// Appends the points at tree positions [begin, end) closer than sqrt(limit2) (at most
  /// that distance) to (qx, qy, qz); the caller leaves room for end - begin + kLanes more.
  /// The coordinate arrays hold kLanes - 1 readable entries past the cloud's end.
  void add_within(const float* __restrict xs, const float* __restrict ys,
                  const float* __restrict zs, std::uint32_t begin, std::uint32_t end, float qx,
                  float qy, float qz, float limit2) {
    float* __restrict d2 = d2_.data();
    std::uint32_t* __restrict position = position_.data();
    std::size_t held = held_;
    const Float4 x0 = {qx, qx, qx, qx}, y0 = {qy, qy, qy, qy}, z0 = {qz, qz, qz, qz};
    for (std::uint32_t j = begin; j < end; j += kLanes) {
      Float4 x, y, z;
      std::memcpy(&x, xs + j, sizeof x);
      std::memcpy(&y, ys + j, sizeof y);
      std::memcpy(&z, zs + j, sizeof z);
      const Float4 dx = x - x0, dy = y - y0, dz = z - z0;
      const Float4 d = dx * dx + dy * dy + dz * dz;
      for (std::uint32_t lane = 0; lane < kLanes; ++lane) {
        // Written always, kept when within the limit and the range: no branch.
        d2[held] = d[lane];
        position[held] = j + lane;
        held += static_cast<std::size_t>((d[lane] <= limit2) & (j + lane < end));
      }
    }
    held_ = held;
  }

  /// Keeps the k nearest (k <= size()), ties at the k-th distance broken by the lower tree
  /// position, and returns the k-th squared distance. The k-th distance is bracketed by
  /// counting (branch-free, a lane block at a time) until a handful of candidates remain
  /// undecided, which are then sorted: several times cheaper than std::nth_element on
  /// these few dozen candidates, whose partition steps mispredict about every other branch.
  float keep_nearest(std::size_t k, float bound2) {
    constexpr std::size_t kSortBelow = 8;
    for (std::size_t i = held_; i % kLanes != 0; ++i)
      d2_[i] = std::numeric_limits<float>::infinity();
    const std::size_t padded = (held_ + kLanes - 1) / kLanes * kLanes;
    // Invariant: at most lo holds count_lo < k candidates, at most hi count_hi >= k. lo
    // starts just below 0 (no distance is negative): the bracket spans the distances, not
    // more, so that interpolating in it starts well.
    float hi = std::isinf(bound2) ? farthest2() : bound2;
    float lo = -hi * 1e-6f - std::numeric_limits<float>::min();
    std::size_t count_lo = 0, count_hi = held_;
    int last_side = 0, repeats = 0;  // the bracket the last steps moved, how many in a row
    while (count_hi - count_lo > kSortBelow) {
      // The counts of points within a distance grow about linearly with its square on the
      // surfaces a LiDAR samples: interpolate, but halve after two steps that moved the
      // same bracket, which bounds the steps whatever the distances.
      const bool halve = repeats >= 2;
      float mid = halve ? lo + 0.5f * (hi - lo)
                        : lo + (hi - lo) * (static_cast<float>(k - count_lo) - 0.5f) /
                                   static_cast<float>(count_hi - count_lo);
      if (!(mid > lo && mid < hi)) mid = lo + 0.5f * (hi - lo);
      if (!(mid > lo && mid < hi)) break;  // adjacent floats: the undecided ones all equal hi
      const std::size_t count = count_at_most(padded, mid);
      const int side = count >= k ? 1 : -1;
      if (side > 0) {
        hi = mid;
        count_hi = count;
      } else {
        lo = mid;
        count_lo = count;
      }
      repeats = halve ? 0 : (side == last_side ? repeats + 1 : 1);
      last_side = side;
    }
    // Those at most lo are kept; the undecided ones (lo, hi] go to the boundary list, of
    // which the k - count_lo nearest are kept after them.
    std::size_t kept = 0, undecided = 0;
    {
      // Into the spare arrays (restrict: no aliasing for the compiler to fear), then swapped.
      const float* __restrict from_d2 = d2_.data();
      const std::uint32_t* __restrict from_position = position_.data();
      float* __restrict to_d2 = spare_d2_.data();
      std::uint32_t* __restrict to_position = spare_position_.data();
      std::pair<float, std::uint32_t>* __restrict boundary = boundary_.data();
      for (std::size_t i = 0; i < held_; ++i) {  // no branch: written always, counted when kept
        const float d = from_d2[i];
        const std::uint32_t position = from_position[i];
        to_d2[kept] = d;
        to_position[kept] = position;
        kept += static_cast<std::size_t>(d <= lo);
        boundary[undecided] = {d, position};
        undecided += static_cast<std::size_t>((d > lo) & (d <= hi));
      }
      d2_.swap(spare_d2_);
      position_.swap(spare_position_);
    }
    const std::size_t need = k - kept;
    for (std::size_t i = 1; i < undecided; ++i) {  // insertion sort: a handful, but for ties
      const auto entry = boundary_[i];
      std::size_t j = i;
      for (; j > 0 && entry < boundary_[j - 1]; --j) boundary_[j] = boundary_[j - 1];
      boundary_[j] = entry;
    }
    for (std::size_t i = 0; i < need; ++i) {
      d2_[kept] = boundary_[i].first;
      position_[kept] = boundary_[i].second;
      ++kept;
    }
    held_ = kept;
    return boundary_[need - 1].first;
  }

 private:
  std::size_t count_at_most(std::size_t padded, float limit) const {
    const Float4 one = {1, 1, 1, 1}, zero = {0, 0, 0, 0}, bound = {limit, limit, limit, limit};
    Float4 lanes = zero;
    for (std::size_t i = 0; i < padded; i += kLanes) {
      Float4 v;
      std::memcpy(&v, d2_.data() + i, sizeof v);
      lanes += v <= bound ? one : zero;
    }
    return static_cast<std::size_t>((lanes[0] + lanes[1]) + (lanes[2] + lanes[3]));
  }

  std::vector<float> d2_, spare_d2_;
  std::vector<std::uint32_t> position_, spare_position_;
  std::vector<std::pair<float, std::uint32_t>> boundary_;
  std::size_t held_ = 0;
};

/// KD-tree over the cloud with leaves of [leaf_min, 2 leaf_min) points (fewer only when the
/// cloud is), the points copied in tree order as structure of arrays.
class LeafTree {
 public:
  struct Node {
    Box box;
    std::uint32_t begin = 0, end = 0;    ///< the node's points: tree positions [begin, end)
    std::int32_t left = -1, right = -1;  ///< children; -1 for a leaf
    /// Leaves: the squared diagonal of the smallest node holding this leaf and >= k points,
    /// a bound on the k-th distance of every point in the leaf.
    float reach2 = 0;
  };

  LeafTree(const std::vector<data::Point>& points, std::size_t k, std::size_t leaf_min)
      : k_(k), leaf_min_(leaf_min) {
    // Built on copies of the coordinates beside their indices: the median splits then
    // compare contiguous values instead of reaching into the cloud through an index.
    entries_.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      entries_[i] = {{points[i].x, points[i].y, points[i].z}, static_cast<std::uint32_t>(i)};
    }
    nodes.reserve(2 * (points.size() / leaf_min + 1));
    build(0, static_cast<std::uint32_t>(points.size()), 0.0f);
    // Padded for the lane blocks of Candidates::add_within, which count none of the padding.
    order.resize(entries_.size());
    x.resize(entries_.size() + kLanes - 1);
    y.resize(entries_.size() + kLanes - 1);
    z.resize(entries_.size() + kLanes - 1);
    for (std::size_t i = 0; i < entries_.size(); ++i) {
      order[i] = entries_[i].index;
      x[i] = entries_[i].xyz[0];
      y[i] = entries_[i].xyz[1];
      z[i] = entries_[i].xyz[2];
    }
    entries_ = {};
  }

  /// Appends the leaves whose box lies within squared distance `reach2` of `box`, with that
  /// distance.
  void leaves_near(const Box& box, float reach2,
                   std::vector<std::pair<float, std::uint32_t>>& out) const {
    visit_near(0, box, reach2, out);
  }

  std::vector<std::uint32_t> order;   ///< tree position -> index into the cloud
  std::vector<float> x, y, z;         ///< coordinates by tree position
  std::vector<Node> nodes;            ///< nodes[0] the root
  std::vector<std::uint32_t> leaves;  ///< the leaves' node ids, in tree order

 private:
  struct Entry {
    float xyz[3];
    std::uint32_t index;
  };
  std::vector<Entry> entries_;  ///< during the build: the points in tree order
  std::size_t k_, leaf_min_;

  std::uint32_t build(std::uint32_t begin, std::uint32_t end, float reach2) {
    Node node;
    node.begin = begin;
    node.end = end;
    for (int a = 0; a < 3; ++a) {
      node.box.lo[a] = std::numeric_limits<float>::infinity();
      node.box.hi[a] = -std::numeric_limits<float>::infinity();
    }  // lane 3 stays 0
    for (std::uint32_t i = begin; i < end; ++i) {
      const float* c = entries_[i].xyz;
      for (int a = 0; a < 3; ++a) {
        node.box.lo[a] = std::min(node.box.lo[a], c[a]);
        node.box.hi[a] = std::max(node.box.hi[a], c[a]);
      }
    }
    if (end - begin >= k_) {
      reach2 = 0;
      for (int a = 0; a < 3; ++a) {
        const float side = node.box.hi[a] - node.box.lo[a];
        reach2 += side * side;
      }
    }
    node.reach2 = reach2;
    const auto id = static_cast<std::uint32_t>(nodes.size());
    nodes.push_back(node);
    if (end - begin < 2 * leaf_min_) {
      leaves.push_back(id);
      return id;
    }
    int axis = 0;
    for (int a = 1; a < 3; ++a) {
      if (node.box.hi[a] - node.box.lo[a] > node.box.hi[axis] - node.box.lo[axis]) axis = a;
    }
    const std::uint32_t mid = begin + (end - begin) / 2;
    std::nth_element(entries_.begin() + begin, entries_.begin() + mid, entries_.begin() + end,
                     [axis](const Entry& a, const Entry& b) { return a.xyz[axis] < b.xyz[axis]; });
    const std::uint32_t left = build(begin, mid, reach2);
    const std::uint32_t right = build(mid, end, reach2);
    nodes[id].left = static_cast<std::int32_t>(left);
    nodes[id].right = static_cast<std::int32_t>(right);
    return id;
  }

  void visit_near(std::uint32_t id, const Box& box, float reach2,
                  std::vector<std::pair<float, std::uint32_t>>& out) const {
    const Node& node = nodes[id];
    const float d2 = box_box_distance2(node.box, box);
    if (d2 > reach2) return;
    if (node.left < 0) {
      out.emplace_back(d2, id);
      return;
    }
    visit_near(static_cast<std::uint32_t>(node.left), box, reach2, out);
    visit_near(static_cast<std::uint32_t>(node.right), box, reach2, out);
  }
};

}  // namespace

void for_each_k_nearest(const std::vector<data::Point>& points, std::size_t k,
                        const NeighbourhoodVisitor& visit) {
  if (k < 1) fail("k nearest neighbours: k must be >= 1, got {}", k);
  if (points.size() >= std::numeric_limits<std::uint32_t>::max()) {
    fail("k nearest neighbours: {} points, at most {} are supported", points.size(),
         std::numeric_limits<std::uint32_t>::max() - 1);
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      fail("k nearest neighbours: point {} is not finite ({}, {}, {})", i, p.x, p.y, p.z);
    }
  }
  if (points.empty()) return;
  const std::size_t kk = std::min(k, points.size());
  const std::size_t leaf_min = 32;  // leaves of 32-63 points: the fastest of 8-40 on KITTI scans
  const LeafTree tree(points, kk, leaf_min);
  const float* xs = tree.x.data();
  const float* ys = tree.y.data();
  const float* zs = tree.z.data();

  // Once more than `tighten_at` candidates are held, the k nearest are kept and the bound
  // shrinks to the k-th distance.
  const std::size_t tighten_at = 2 * kk;
  Candidates candidates(tighten_at + 2 * leaf_min + kLanes);
  std::vector<std::pair<float, std::uint32_t>> near;
  std::vector<std::uint32_t> neighbour_index(kk);
  std::vector<float> neighbour_x(kk), neighbour_y(kk), neighbour_z(kk);
  const Neighbourhood neighbourhood{neighbour_index.data(), neighbour_x.data(), neighbour_y.data(),
                                    neighbour_z.data(), kk};

  for (const std::uint32_t leaf_id : tree.leaves) {
    const auto& leaf = tree.nodes[leaf_id];
    const std::uint32_t begin = leaf.begin, end = leaf.end;
    near.clear();
    tree.leaves_near(leaf.box, leaf.reach2 * kPruneSlack, near);
    // Nearest boxes first, the own leaf before the others: a point's bound shrinks early,
    // and since a point's distance to a box is at least its leaf's, the first box beyond
    // the bound ends the scan.
    for (auto& [d2, id] : near) {
      if (id == leaf_id) d2 = -1;
    }
    std::sort(near.begin(), near.end());

    float previous_kth2 = -1;  // the previous point's k-th squared distance, -1 for none
    float px = 0, py = 0, pz = 0;
    for (std::uint32_t q = begin; q < end; ++q) {
      const float qx = xs[q], qy = ys[q], qz = zs[q];
      const Float4 point = {qx, qy, qz, 0};
      // The previous point's k neighbours lie within its k-th distance plus the step
      // between the two points (triangle inequality): a bound before the first distance.
      float limit2 = std::numeric_limits<float>::infinity();
      if (previous_kth2 >= 0) {
        const float dx = qx - px, dy = qy - py, dz = qz - pz;
        const float reach = std::sqrt(previous_kth2) + std::sqrt(dx * dx + dy * dy + dz * dz);
        limit2 = reach * reach * kBoundSlack;
      }
      candidates.clear();
      for (const auto& [box_d2, id] : near) {
        if (box_d2 > limit2 * kPruneSlack) break;
        const auto& other = tree.nodes[id];
        if (box_distance2(other.box, point) > limit2 * kPruneSlack) continue;
        candidates.add_within(xs, ys, zs, other.begin, other.end, qx, qy, qz, limit2);
        if (candidates.size() > tighten_at || (std::isinf(limit2) && candidates.size() >= kk)) {
          limit2 = candidates.keep_nearest(kk, limit2);
        }
      }
      LIDARPR_CHECK(candidates.size() >= kk, "k nearest neighbours: {} candidates for k = {}",
                    candidates.size(), kk);
      previous_kth2 =
          candidates.size() > kk ? candidates.keep_nearest(kk, limit2) : candidates.farthest2();
      px = qx;
      py = qy;
      pz = qz;
      const std::uint32_t* positions = candidates.positions();
      for (std::size_t j = 0; j < kk; ++j) {
        const std::uint32_t position = positions[j];
        neighbour_index[j] = tree.order[position];
        neighbour_x[j] = xs[position];
        neighbour_y[j] = ys[position];
        neighbour_z[j] = zs[position];
      }
      visit(tree.order[q], neighbourhood);
    }
  }
}

}  // namespace lidarpr::projection
