#include "sim/world_builder.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "core/error.h"

namespace lidarpr::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// A rectangle on the ground plane, for overlap tests between placed objects.
struct Footprint {
  Eigen::Vector2d center;
  Eigen::Vector2d half;  // along, across (object frame)
  double yaw = 0;
};

// Separating-axis test between two oriented rectangles.
bool overlap(const Footprint& a, const Footprint& b) {
  const Eigen::Vector2d axes[4] = {{std::cos(a.yaw), std::sin(a.yaw)},
                                   {-std::sin(a.yaw), std::cos(a.yaw)},
                                   {std::cos(b.yaw), std::sin(b.yaw)},
                                   {-std::sin(b.yaw), std::cos(b.yaw)}};
  const Eigen::Vector2d delta = b.center - a.center;
  for (const auto& axis : axes) {
    auto radius = [&](const Footprint& f) {
      const Eigen::Vector2d u(std::cos(f.yaw), std::sin(f.yaw)),
          v(-std::sin(f.yaw), std::cos(f.yaw));
      return f.half.x() * std::abs(u.dot(axis)) + f.half.y() * std::abs(v.dot(axis));
    };
    if (std::abs(delta.dot(axis)) > radius(a) + radius(b)) return false;
  }
  return true;
}

/// Places objects next to the road: keeps them off every part of the road (the path may
/// cross or revisit itself) and apart from each other.
class Placer {
 public:
  Placer(const Path& road, const Terrain& terrain, double road_half)
      : road_(road), terrain_(terrain), road_half_(road_half) {}

  double road_half() const { return road_half_; }
  const Terrain& terrain() const { return terrain_; }

  /// Object frame at arc length s, `lateral` to the left of the road [m].
  Footprint frame(double s, double lateral, double along, double across,
                  double yaw_offset = 0) const {
    const double heading = road_.heading(s);
    const Eigen::Vector2d left(-std::sin(heading), std::cos(heading));
    return {road_.point(s) + lateral * left, {along, across}, heading + yaw_offset};
  }

  /// True when `f` keeps `clearance` metres from the road centre line everywhere and
  /// overlaps nothing placed so far.
  bool free(const Footprint& f, double clearance) const {
    if (!free_of_road(f, clearance)) return false;
    for (const auto key : keys(f)) {
      auto it = cells_.find(key);
      if (it == cells_.end()) continue;
      for (const auto index : it->second) {
        if (overlap(f, footprints_[index])) return false;
      }
    }
    return true;
  }

  /// True when `f` keeps `clearance` metres from the road centre line (other objects may
  /// overlap it).
  bool free_of_road(const Footprint& f, double clearance) const {
    const Eigen::Vector2d u(std::cos(f.yaw), std::sin(f.yaw)), v(-std::sin(f.yaw), std::cos(f.yaw));
    for (int i = -1; i <= 1; ++i) {
      for (int j = -1; j <= 1; ++j) {
        const Eigen::Vector2d p = f.center + i * f.half.x() * u + j * f.half.y() * v;
        if (road_.nearest(p, std::min(clearance + 0.5, 11.5)).distance < clearance) return false;
      }
    }
    return true;
  }

  void occupy(const Footprint& f) {
    footprints_.push_back(f);
    for (const auto key : keys(f)) cells_[key].push_back(footprints_.size() - 1);
  }

  double ground(const Eigen::Vector2d& p) const { return terrain_.height(p.x(), p.y()); }

  /// Appends a box standing on the ground (bottom sunk 0.5 m so slopes leave no gap).
  void box(std::vector<Primitive>& out, Category category, float reflectivity, std::uint32_t object,
           const Footprint& f, double bottom, double top, bool on_ground = true) const {
    const double base = on_ground ? ground(f.center) : 0.0;
    const double low = on_ground && bottom <= 0 ? base + bottom - 0.5 : base + bottom;
    Primitive p;
    p.shape = Shape::kBox;
    p.category = category;
    p.reflectivity = reflectivity;
    p.object = object;
    p.center = Eigen::Vector3d(f.center.x(), f.center.y(), 0.5 * (low + base + top));
    p.half = Eigen::Vector3d(f.half.x(), f.half.y(), 0.5 * (base + top - low));
    p.yaw = f.yaw;
    out.push_back(p);
  }

  std::uint32_t new_object() { return next_object_++; }

 private:
  static constexpr double kHash = 16.0;
  std::vector<std::int64_t> keys(const Footprint& f) const {
    const double r = f.half.norm();
    std::vector<std::int64_t> out;
    for (auto y = static_cast<std::int64_t>(std::floor((f.center.y() - r) / kHash));
         y <= static_cast<std::int64_t>(std::floor((f.center.y() + r) / kHash)); ++y) {
      for (auto x = static_cast<std::int64_t>(std::floor((f.center.x() - r) / kHash));
           x <= static_cast<std::int64_t>(std::floor((f.center.x() + r) / kHash)); ++x) {
        out.push_back(x * 1000003 + y);
      }
    }
    return out;
  }

  const Path& road_;
  const Terrain& terrain_;
  double road_half_;
  std::vector<Footprint> footprints_;
  std::unordered_map<std::int64_t, std::vector<std::size_t>> cells_;
  std::uint32_t next_object_ = 1;
};

enum class Kind {
  kBuilding,
  kTree,
  kPole,
  kSign,
  kFence,
  kCar,
  kRack,
  kPallet,
  kForklift,
  kContainer,
  kHedge,
  kBush,
  kVerge,
  kBin,
  kBollard,
  kBike,
  kTerrace
};

/// One object of a street-block template, in block coordinates.
struct Spec {
  Kind kind;
  double u;        // along the block [m]
  double lateral;  // left of the road centre [m]; negative = right side
  double a, b, c;  // kind-specific sizes [m]
  float reflectivity;
};

struct Block {
  double length = 50;
  std::vector<Spec> specs;
};

// --- object makers: each checks its footprint, then appends its primitives ----------------

bool add_building(Placer& pl, std::vector<Primitive>& out, double s, const Spec& sp) {
  // a = frontage, b = depth, c = height. Some buildings get a set-back upper part.
  const Footprint f = pl.frame(s, sp.lateral, 0.5 * sp.a, 0.5 * sp.b);
  if (!pl.free(f, pl.road_half() + 2.5)) return false;
  pl.occupy(f);
  const auto object = pl.new_object();
  // Tall buildings are stepped about 40 % of the time, chosen by their (random) frontage
  // so the template draw sequence stays the same.
  const bool stepped = sp.c > 12 && std::fmod(sp.a * 7.31, 1.0) < 0.4;
  pl.box(out, Category::kBuilding, sp.reflectivity, object, f, 0, stepped ? 0.6 * sp.c : sp.c);
  if (stepped) {
    Footprint upper = f;
    upper.half *= 0.7;
    pl.box(out, Category::kBuilding, sp.reflectivity * 0.9f, object, upper, 0.6 * sp.c - 0.1, sp.c);
  }
  return true;
}

bool add_tree(Placer& pl, std::vector<Primitive>& out, double s, const Spec& sp) {
  // a = trunk height, b = crown radius, c = crown half height.
  const Footprint f = pl.frame(s, sp.lateral, 0.35, 0.35);
  if (!pl.free(f, pl.road_half() + 0.6)) return false;
  pl.occupy(f);
  const auto object = pl.new_object();
  const double base = pl.ground(f.center);
  // A crown reaching over the road is pruned to clear traffic: its lowest point (0.2 c below
  // the trunk top) at least 4 m up, above any sensor mount.
  const bool over_road = std::abs(sp.lateral) - sp.b < pl.road_half() + 0.5;
  const double trunk_height = over_road ? std::max(sp.a, 4.0 + 0.2 * sp.c) : sp.a;
  Primitive trunk;
  trunk.shape = Shape::kCylinder;
  trunk.category = Category::kTrunk;
  trunk.reflectivity = 0.4f;
  trunk.object = object;
  trunk.center = Eigen::Vector3d(f.center.x(), f.center.y(), base + 0.5 * trunk_height - 0.25);
  trunk.half = Eigen::Vector3d(0.12 + 0.03 * sp.b, 0.12 + 0.03 * sp.b, 0.5 * trunk_height + 0.25);
  out.push_back(trunk);
  Primitive crown;
  crown.shape = Shape::kEllipsoid;
  crown.category = Category::kCrown;
  crown.reflectivity = sp.reflectivity;
  crown.object = object;
  crown.center = Eigen::Vector3d(f.center.x(), f.center.y(), base + trunk_height + sp.c * 0.8);
  crown.half = Eigen::Vector3d(sp.b, sp.b, sp.c);
  crown.grain = 0.3f;  // leaf clusters; a beam goes on average ~1.5 m into the crown
  crown.fill = 0.55f;
  out.push_back(crown);
  return true;
}

/// Appends a scatter volume: box (yawed footprint, bottom at the ground) or ellipsoid.
void add_scatter(std::vector<Primitive>& out, Shape shape, Category category, float reflectivity,
                 std::uint32_t object, const Eigen::Vector3d& center, const Eigen::Vector3d& half,
                 double yaw, float grain, float fill) {
  Primitive p;
  p.shape = shape;
  p.category = category;
  p.reflectivity = reflectivity;
  p.object = object;
  p.center = center;
  p.half = half;
  p.yaw = yaw;
  p.grain = grain;
  p.fill = fill;
  out.push_back(p);
}

bool add_hedge(Placer& pl, std::vector<Primitive>& out, double s, const Spec& sp) {
  // a = length, b = depth, c = height: dense small leaves.
  const Footprint f = pl.frame(s, sp.lateral, 0.5 * sp.a, 0.5 * sp.b);
  if (!pl.free(f, pl.road_half() + 2.8)) return false;
  pl.occupy(f);
  const double base = pl.ground(f.center) - 0.3;  // sunk: slopes leave no gap
  add_scatter(out, Shape::kBox, Category::kFoliage, sp.reflectivity, pl.new_object(),
              {f.center.x(), f.center.y(), base + 0.5 * (sp.c + 0.3)},
              {f.half.x(), f.half.y(), 0.5 * (sp.c + 0.3)}, f.yaw, 0.18f, 0.6f);
  return true;
}

bool add_bush(Placer& pl, std::vector<Primitive>& out, double s, const Spec& sp) {
  // a = radius, c = half height.
  const Footprint f = pl.frame(s, sp.lateral, sp.a, sp.a);
  if (!pl.free(f, pl.road_half() + 2.8)) return false;
  pl.occupy(f);
  add_scatter(out, Shape::kEllipsoid, Category::kFoliage, sp.reflectivity, pl.new_object(),
              {f.center.x(), f.center.y(), pl.ground(f.center) + 0.7 * sp.c}, {sp.a, sp.a, sp.c},
              0.0, 0.2f, 0.55f);
  return true;
}

bool add_verge(Placer& pl, std::vector<Primitive>& out, double s, const Spec& sp) {
  // Unmown grass and weeds: a = length, b = depth, c = height. Ground cover under other
  // objects, so it neither checks nor occupies footprints; it only keeps off the sidewalk.
  const Footprint f = pl.frame(s, sp.lateral, 0.5 * sp.a, 0.5 * sp.b);
  if (!pl.free_of_road(f, pl.road_half() + 2.9)) return false;
  const double base = pl.ground(f.center) - 0.2;
  add_scatter(out, Shape::kBox, Category::kFoliage, sp.reflectivity, pl.new_object(),
              {f.center.x(), f.center.y(), base + 0.5 * (sp.c + 0.2)},
              {f.half.x(), f.half.y(), 0.5 * (sp.c + 0.2)}, f.yaw, 0.08f, 0.3f);
  return true;
}

bool add_terrace(Placer& pl, std::vector<Primitive>& out, double s, const Spec& sp) {
  // A front garden raised above the street behind a low retaining wall: a = length,
  // b = depth, c = height. Ground, not an object: it neither checks nor occupies footprints
  // (what stands in the garden stands on it).
  const Footprint f = pl.frame(s, sp.lateral, 0.5 * sp.a, 0.5 * sp.b);
  if (!pl.free_of_road(f, pl.road_half() + 2.9)) return false;
  const auto object = pl.new_object();
  pl.box(out, Category::kGarden, sp.reflectivity, object, f, 0, sp.c);
  // Grass on top: a thin scatter layer, so the lawn is as rough to a beam as a real one.
  const double top = pl.ground(f.center) + sp.c;
  add_scatter(out, Shape::kBox, Category::kGarden, sp.reflectivity, object,
              {f.center.x(), f.center.y(), top + 0.06}, {f.half.x(), f.half.y(), 0.1}, f.yaw, 0.08f,
              0.3f);
  return true;
}

bool add_clutter(Placer& pl, std::vector<Primitive>& out, double s, const Spec& sp) {
  // Street furniture on the sidewalk: bins, bollards, parked bikes (a wiry scatter volume).
  const double size = sp.kind == Kind::kBike ? 0.9 : 0.35;
  const Footprint f = pl.frame(s, sp.lateral, size, sp.kind == Kind::kBike ? 0.3 : 0.35);
  if (!pl.free(f, pl.road_half() + 0.3)) return false;
  pl.occupy(f);
  const auto object = pl.new_object();
  const double base = pl.ground(f.center);
  if (sp.kind == Kind::kBin) {
    pl.box(out, Category::kClutter, sp.reflectivity, object, f, 0, 1.1);
  } else if (sp.kind == Kind::kBollard) {
    Primitive p;
    p.shape = Shape::kCylinder;
    p.category = Category::kClutter;
    p.reflectivity = sp.reflectivity;
    p.object = object;
    p.center = Eigen::Vector3d(f.center.x(), f.center.y(), base + 0.4);
    p.half = Eigen::Vector3d(0.1, 0.1, 0.6);
    out.push_back(p);
  } else {
    add_scatter(out, Shape::kBox, Category::kClutter, sp.reflectivity, object,
                {f.center.x(), f.center.y(), base + 0.55}, {0.9, 0.3, 0.5}, f.yaw, 0.1f, 0.3f);
  }
  return true;
}

bool add_pole(Placer& pl, std::vector<Primitive>& out, double s, const Spec& sp, bool sign) {
  // a = height; signs carry a retro-reflective panel b wide.
  const Footprint f = pl.frame(s, sp.lateral, 0.15, 0.15);
  if (!pl.free(f, pl.road_half() + 0.3)) return false;
  pl.occupy(f);
  const auto object = pl.new_object();
  const double base = pl.ground(f.center);
  Primitive pole;
  pole.shape = Shape::kCylinder;
  pole.category = Category::kPole;
  pole.reflectivity = 0.5f;
  pole.object = object;
  pole.center = Eigen::Vector3d(f.center.x(), f.center.y(), base + 0.5 * sp.a - 0.25);
  pole.half = Eigen::Vector3d(0.08, 0.08, 0.5 * sp.a + 0.25);
  out.push_back(pole);
  if (sign) {
    Footprint panel = f;
    panel.half = Eigen::Vector2d(0.03, 0.5 * sp.b);
    pl.box(out, Category::kSign, 0.95f, object, panel, sp.a - 0.9, sp.a - 0.1);
  }
  return true;
}

bool add_fence(Placer& pl, std::vector<Primitive>& out, double s, const Spec& sp) {
  // a = length, c = height; thick walls when c > 1.8.
  const Footprint f = pl.frame(s, sp.lateral, 0.5 * sp.a, sp.c > 1.8 ? 0.15 : 0.04);
  if (!pl.free(f, pl.road_half() + 2.0)) return false;
  pl.occupy(f);
  pl.box(out, sp.c > 1.8 ? Category::kWall : Category::kFence, sp.reflectivity, pl.new_object(), f,
         0, sp.c);
  return true;
}

bool add_car(Placer& pl, std::vector<Primitive>& out, double s, const Spec& sp, Category category) {
  // a = length, b = width, c = height; a body and a cabin.
  const Footprint f = pl.frame(s, sp.lateral, 0.5 * sp.a, 0.5 * sp.b);
  // Parked in the parking strip beside the carriageway, clear of both driving lanes (a car
  // inside a lane would put a sensor driving that lane inside its body).
  if (!pl.free(f, pl.road_half() + 0.05)) return false;
  pl.occupy(f);
  const auto object = pl.new_object();
  pl.box(out, category, sp.reflectivity, object, f, 0.25, 0.55 * sp.c);
  Footprint cabin = f;
  cabin.half = Eigen::Vector2d(0.28 * sp.a, 0.45 * sp.b);
  pl.box(out, category, 0.15f, object, cabin, 0.55 * sp.c - 0.05, sp.c);
  // Wheels (dark rubber) under the body, and the wing mirrors.
  const Eigen::Vector2d u(std::cos(f.yaw), std::sin(f.yaw)), v(-std::sin(f.yaw), std::cos(f.yaw));
  for (const double along : {-0.3 * sp.a, 0.3 * sp.a}) {
    for (const double side : {-1.0, 1.0}) {
      const Footprint wheel{
          f.center + along * u + side * (0.5 * sp.b - 0.12) * v, {0.32, 0.11}, f.yaw};
      pl.box(out, category, 0.06f, object, wheel, 0, 0.64);
    }
  }
  for (const double side : {-1.0, 1.0}) {
    const Footprint mirror{
        f.center + 0.12 * sp.a * u + side * (0.5 * sp.b + 0.1) * v, {0.08, 0.1}, f.yaw};
    pl.box(out, category, sp.reflectivity, object, mirror, 0.55 * sp.c - 0.05, 0.55 * sp.c + 0.1);
  }
  return true;
}

bool add_rack(Placer& pl, std::vector<Primitive>& out, double s, const Spec& sp, Rng& rng) {
  // a = length, b = depth, c = height: uprights, shelf levels and goods on the shelves.
  const Footprint f = pl.frame(s, sp.lateral, 0.5 * sp.a, 0.5 * sp.b);
  if (!pl.free(f, pl.road_half() + 0.1)) return false;
  pl.occupy(f);
  const auto object = pl.new_object();
  const Eigen::Vector2d u(std::cos(f.yaw), std::sin(f.yaw)), v(-std::sin(f.yaw), std::cos(f.yaw));
  const int bays = std::max(1, static_cast<int>(sp.a / 2.7));
  for (int i = 0; i <= bays; ++i) {
    for (int side : {-1, 1}) {
      Footprint post{
          f.center + (-0.5 * sp.a + sp.a * i / bays) * u + side * (0.5 * sp.b - 0.05) * v,
          {0.05, 0.05},
          f.yaw};
      pl.box(out, Category::kRack, 0.55f, object, post, 0, sp.c);
    }
  }
  const int levels = std::max(2, static_cast<int>(sp.c / 1.6));
  for (int level = 0; level < levels; ++level) {
    const double z = 0.15 + level * sp.c / levels;
    pl.box(out, Category::kRack, 0.6f, object, f, z, z + 0.08);
    // Goods on this level, bay by bay (movable between sessions).
    for (int bay = 0; bay < bays; ++bay) {
      if (!rng.bernoulli(0.65)) continue;
      Footprint goods{f.center + (-0.5 * sp.a + sp.a * (bay + 0.5) / bays) * u,
                      {0.5 * sp.a / bays - 0.15, 0.5 * sp.b - 0.1},
                      f.yaw};
      const double height = rng.uniform(0.5, std::min(1.3, sp.c / levels - 0.2));
      pl.box(out, Category::kParked, static_cast<float>(rng.uniform(0.2, 0.6)), pl.new_object(),
             goods, z + 0.08, z + 0.08 + height);
    }
  }
  return true;
}

bool add_stack(Placer& pl, std::vector<Primitive>& out, double s, const Spec& sp,
               Category category) {
  // Pallet stacks and containers: a = length, b = width, c = height.
  const Footprint f = pl.frame(s, sp.lateral, 0.5 * sp.a, 0.5 * sp.b);
  if (!pl.free(f, pl.road_half() + 0.2)) return false;
  pl.occupy(f);
  pl.box(out, category, sp.reflectivity, pl.new_object(), f, 0, sp.c);
  return true;
}

bool add_forklift(Placer& pl, std::vector<Primitive>& out, double s, const Spec& sp) {
  const Footprint f = pl.frame(s, sp.lateral, 1.2, 0.6);
  if (!pl.free(f, pl.road_half() + 0.2)) return false;
  pl.occupy(f);
  const auto object = pl.new_object();
  pl.box(out, Category::kParked, 0.7f, object, f, 0.1, 1.2);  // body, painted
  Footprint mast = f;
  mast.center += 1.25 * Eigen::Vector2d(std::cos(f.yaw), std::sin(f.yaw));
  mast.half = Eigen::Vector2d(0.08, 0.45);
  pl.box(out, Category::kParked, 0.5f, object, mast, 0, 2.3);
  Footprint guard = f;
  guard.half = Eigen::Vector2d(0.5, 0.55);
  pl.box(out, Category::kParked, 0.4f, object, guard, 2.0, 2.1);
  return true;
}

bool place(Placer& pl, std::vector<Primitive>& out, double s, const Spec& sp, Rng& rng) {
  switch (sp.kind) {
    case Kind::kBuilding:
      return add_building(pl, out, s, sp);
    case Kind::kTree:
      return add_tree(pl, out, s, sp);
    case Kind::kPole:
      return add_pole(pl, out, s, sp, false);
    case Kind::kSign:
      return add_pole(pl, out, s, sp, true);
    case Kind::kFence:
      return add_fence(pl, out, s, sp);
    case Kind::kCar:
      return add_car(pl, out, s, sp, Category::kParked);
    case Kind::kRack:
      return add_rack(pl, out, s, sp, rng);
    case Kind::kPallet:
      return add_stack(pl, out, s, sp, Category::kParked);
    case Kind::kForklift:
      return add_forklift(pl, out, s, sp);
    case Kind::kContainer:
      return add_stack(pl, out, s, sp, Category::kBuilding);
    case Kind::kHedge:
      return add_hedge(pl, out, s, sp);
    case Kind::kBush:
      return add_bush(pl, out, s, sp);
    case Kind::kVerge:
      return add_verge(pl, out, s, sp);
    case Kind::kTerrace:
      return add_terrace(pl, out, s, sp);
    case Kind::kBin:
    case Kind::kBollard:
    case Kind::kBike:
      return add_clutter(pl, out, s, sp);
  }
  return false;
}

// --- street-block templates ------------------------------------------------------------------

Block outdoor_block(Rng& rng, double road_half) {
  Block block;
  block.length = rng.uniform(40, 70);
  const bool parking = rng.bernoulli(0.95);
  for (int side : {-1, 1}) {
    const double sidewalk = road_half + 3.0;
    const double setback = rng.uniform(0.8, 3.5);
    for (double u = rng.uniform(0, 4); u < block.length;) {
      const double width = rng.uniform(8, 22);
      if (u + width > block.length + 4) break;
      const double depth = rng.uniform(8, 16);
      const double height = rng.bernoulli(0.1) ? rng.uniform(20, 35) : rng.uniform(5, 18);
      block.specs.push_back({Kind::kBuilding, u + 0.5 * width,
                             side * (sidewalk + setback + 0.5 * depth), width, depth, height,
                             static_cast<float>(rng.uniform(0.3, 0.5))});
      u += width;
      if (rng.bernoulli(0.35)) {
        const double gap = rng.uniform(4, 12);
        if (rng.bernoulli(0.5)) {
          block.specs.push_back({Kind::kFence, u + 0.5 * gap, side * (sidewalk + 0.5), gap - 1, 0,
                                 rng.bernoulli(0.3) ? 2.2 : rng.uniform(0.9, 1.6),
                                 static_cast<float>(rng.uniform(0.3, 0.55))});
        }
        u += gap;
      } else {
        u += rng.uniform(0.5, 1.5);
      }
    }
    if (rng.bernoulli(0.85)) {
      // Crowns narrow enough to stay over the sidewalk keep their low branches; wider ones
      // reach over the road and are pruned high (add_tree).
      const double crown = rng.uniform(1.2, 2.6);
      for (double u = rng.uniform(2, 6); u < block.length; u += rng.uniform(5, 9)) {
        // Street trees, poles and furniture stand at the back of the sidewalk, leaving the
        // parking strip along the kerb (cars at road_half + 1.05) free.
        block.specs.push_back({Kind::kTree, u, side * (road_half + 2.5), rng.uniform(1.5, 2.6),
                               crown, crown * rng.uniform(0.8, 1.3),
                               static_cast<float>(rng.uniform(0.4, 0.6))});
      }
    }
    // Back gardens behind the buildings: trees, bushes and sheds out to the next street.
    for (auto item = 6 + rng.uniform_index(7); item > 0; --item) {
      const double pick = rng.uniform(), u = rng.uniform(0, block.length);
      const double lateral = side * (sidewalk + rng.uniform(10, 30));
      if (pick < 0.55) {
        const double crown = rng.uniform(1.5, 3.5);
        block.specs.push_back({Kind::kTree, u, lateral, rng.uniform(1.2, 2.5), crown,
                               crown * rng.uniform(0.8, 1.3),
                               static_cast<float>(rng.uniform(0.4, 0.6))});
      } else if (pick < 0.85) {
        const double radius = rng.uniform(0.8, 2.0);
        block.specs.push_back({Kind::kBush, u, lateral, radius, 0, radius * rng.uniform(0.6, 1.0),
                               static_cast<float>(rng.uniform(0.4, 0.6))});
      } else {
        block.specs.push_back({Kind::kBuilding, u, lateral, rng.uniform(2.5, 5),
                               rng.uniform(2.5, 4), rng.uniform(2.2, 3.0),
                               static_cast<float>(rng.uniform(0.3, 0.6))});
      }
    }
    // The houses of the next street, seen through the gaps between the near ones.
    for (double u = rng.uniform(0, 6); u < block.length; u += rng.uniform(9, 16)) {
      const double depth = rng.uniform(8, 12);
      block.specs.push_back({Kind::kBuilding, u, side * (sidewalk + rng.uniform(28, 36)),
                             rng.uniform(8, 14), depth, rng.uniform(5, 12),
                             static_cast<float>(rng.uniform(0.3, 0.5))});
      const double crown = rng.uniform(1.5, 3.5);
      block.specs.push_back({Kind::kTree, u + rng.uniform(-6, 6),
                             side * (sidewalk + rng.uniform(18, 26)), rng.uniform(1.2, 2.5), crown,
                             crown * rng.uniform(0.8, 1.3),
                             static_cast<float>(rng.uniform(0.4, 0.6))});
    }
    // Trees in front gardens, behind the sidewalk.
    for (auto tree = rng.uniform_index(6); tree > 0; --tree) {
      const double crown = rng.uniform(1.2, 3.0);
      block.specs.push_back({Kind::kTree, rng.uniform(0, block.length),
                             side * (sidewalk + crown + rng.uniform(0.5, 4.0)),
                             rng.uniform(1.5, 3.0), crown, crown * rng.uniform(0.8, 1.3),
                             static_cast<float>(rng.uniform(0.4, 0.6))});
    }
    for (double u = rng.uniform(3, 20); u < block.length; u += rng.uniform(20, 30)) {
      const bool sign = rng.bernoulli(0.3);
      block.specs.push_back({sign ? Kind::kSign : Kind::kPole, u, side * (road_half + 2.4),
                             sign ? rng.uniform(2.5, 3.5) : rng.uniform(6, 9),
                             rng.uniform(0.6, 1.2), 0, 0.5f});
    }
    // Vegetation and street furniture: the clutter of a real residential street.
    if (rng.bernoulli(0.7)) {
      // Short patches, so that a curving street keeps them off the sidewalk.
      const double depth = rng.uniform(2, 5), height = rng.uniform(0.15, 0.4);
      for (double u = rng.uniform(0, 3); u < block.length; u += rng.uniform(9, 14)) {
        block.specs.push_back({Kind::kVerge, u + 4, side * (sidewalk + 0.2 + 0.5 * depth), 8, depth,
                               height, static_cast<float>(rng.uniform(0.2, 0.35))});
      }
    }
    if (rng.bernoulli(0.75)) {
      const double depth = rng.uniform(8, 25), height = rng.uniform(0.25, 0.8);
      for (double u = rng.uniform(0, 3); u < block.length; u += rng.uniform(13, 18)) {
        block.specs.push_back({Kind::kTerrace, u + 6, side * (sidewalk + 0.2 + 0.5 * depth), 12,
                               depth, height, static_cast<float>(rng.uniform(0.2, 0.35))});
      }
    }
    // Front-garden boundaries along the back of the sidewalk, nearly continuous as in a
    // residential street: hedges, fences and low walls, with gaps for gates and driveways.
    const double hedge_depth = rng.uniform(0.5, 0.9), hedge_height = rng.uniform(1.5, 3.2);
    for (double u = rng.uniform(0, 2); u < block.length;) {
      const double length = rng.uniform(4, 14), pick = rng.uniform();
      if (pick < 0.6) {
        block.specs.push_back({Kind::kHedge, u + 0.5 * length,
                               side * (sidewalk + 0.2 + 0.5 * hedge_depth), length, hedge_depth,
                               hedge_height * rng.uniform(0.85, 1.15),
                               static_cast<float>(rng.uniform(0.4, 0.6))});
      } else if (pick < 0.93) {
        block.specs.push_back({Kind::kFence, u + 0.5 * length, side * (sidewalk + 0.3), length, 0,
                               rng.uniform(0.8, 1.8), static_cast<float>(rng.uniform(0.3, 0.55))});
      }
      u += length + rng.uniform(0.5, 3);
    }
    for (auto bush = 2 + rng.uniform_index(6); bush > 0; --bush) {
      const double radius = rng.uniform(0.5, 1.3);
      block.specs.push_back({Kind::kBush, rng.uniform(0, block.length),
                             side * (sidewalk + radius + rng.uniform(0.2, 3.0)), radius, 0,
                             radius * rng.uniform(0.6, 1.0),
                             static_cast<float>(rng.uniform(0.4, 0.6))});
    }
    for (double u = rng.uniform(2, 12); u < block.length; u += rng.uniform(8, 20)) {
      const double pick = rng.uniform();
      const Kind kind = pick < 0.4 ? Kind::kBin : pick < 0.7 ? Kind::kBollard : Kind::kBike;
      block.specs.push_back({kind, u, side * (road_half + rng.uniform(2.4, 2.8)), 0, 0, 0,
                             static_cast<float>(rng.uniform(0.25, 0.6))});
    }
    if (parking) {
      for (double u = rng.uniform(1, 5); u < block.length; u += rng.uniform(5.5, 7.5)) {
        if (!rng.bernoulli(0.85)) continue;
        const bool van = rng.bernoulli(0.2);
        block.specs.push_back({Kind::kCar, u, side * (road_half + 1.05),
                               van ? 5.2 : rng.uniform(3.9, 4.7), van ? 2.0 : rng.uniform(1.7, 1.9),
                               van ? 2.3 : rng.uniform(1.4, 1.75),
                               static_cast<float>(rng.uniform(0.25, 0.6))});
      }
    }
  }
  return block;
}

Block indoor_block(Rng& rng, double road_half) {
  Block block;
  block.length = rng.uniform(30, 50);
  for (int side : {-1, 1}) {
    const double depth = rng.uniform(1.0, 1.4);
    const double height = rng.uniform(3.5, 7.0);
    for (double u = rng.uniform(0, 2); u < block.length;) {
      const double length = rng.uniform(8, 20);
      if (u + length > block.length + 3) break;
      block.specs.push_back({Kind::kRack, u + 0.5 * length, side * (road_half + 0.6 + 0.5 * depth),
                             length, depth, height, 0.55f});
      u += length + (rng.bernoulli(0.4) ? rng.uniform(2.5, 5) : 0.3);
    }
    for (double u = rng.uniform(2, 8); u < block.length; u += rng.uniform(6, 14)) {
      if (rng.bernoulli(0.5)) {
        block.specs.push_back({Kind::kPallet, u, side * (road_half - 0.3), 1.2, 1.0,
                               rng.uniform(0.15, 1.6), static_cast<float>(rng.uniform(0.25, 0.6))});
      } else if (rng.bernoulli(0.3)) {
        block.specs.push_back({Kind::kForklift, u, side * (road_half - 0.4), 0, 0, 0, 0.7f});
      }
    }
  }
  return block;
}

Block yard_block(Rng& rng, double road_half) {
  Block block;
  block.length = rng.uniform(35, 60);
  for (int side : {-1, 1}) {
    for (double u = rng.uniform(0, 5); u < block.length;) {
      const double length = rng.bernoulli(0.5) ? 6.06 : 12.19;
      const double height = rng.bernoulli(0.3) ? 5.2 : 2.6;  // stacked two high
      block.specs.push_back({Kind::kContainer, u + 0.5 * length, side * (road_half + 3.0 + 1.22),
                             length, 2.44, height, static_cast<float>(rng.uniform(0.3, 0.7))});
      u += length + (rng.bernoulli(0.4) ? rng.uniform(3, 8) : 0.4);
    }
    for (double u = rng.uniform(2, 6); u < block.length; u += rng.uniform(4, 10)) {
      if (rng.bernoulli(0.5)) {
        block.specs.push_back({Kind::kPallet, u, side * (road_half + 1.2), 1.2, 1.0,
                               rng.uniform(0.15, 1.8), static_cast<float>(rng.uniform(0.25, 0.6))});
      }
    }
    for (double u = rng.uniform(5, 25); u < block.length; u += rng.uniform(25, 35)) {
      block.specs.push_back(
          {Kind::kPole, u, side * (road_half + 0.5), rng.uniform(8, 11), 0, 0, 0.5f});
    }
    if (rng.bernoulli(0.5)) {
      block.specs.push_back({Kind::kFence, 0.5 * block.length, side * (road_half + 9.0),
                             block.length - 2, 0, rng.uniform(1.8, 2.4), 0.3f});
    }
  }
  return block;
}

// Varies a template instance a little, so repeated blocks look alike without being copies.
Spec jitter(Spec spec, Rng& rng) {
  spec.u += rng.uniform(-0.4, 0.4);
  if (spec.kind == Kind::kBuilding) spec.c *= rng.uniform(0.9, 1.1);
  if (spec.kind == Kind::kTree) spec.b *= rng.uniform(0.85, 1.15);
  return spec;
}

// --- warehouse hall ---------------------------------------------------------------------------

struct Hall {
  Eigen::Vector2d low, high;
  double height = 8.5;
  bool inside(const Eigen::Vector2d& p) const {
    return p.x() > low.x() && p.x() < high.x() && p.y() > low.y() && p.y() < high.y();
  }
};

// Walls of the hall with a door wherever the road crosses them, a lintel above each door,
// a roof and a grid of columns.
void add_hall(Placer& pl, std::vector<Primitive>& out, const Path& road, const Hall& hall) {
  const Eigen::Vector2d corners[4] = {
      hall.low, {hall.high.x(), hall.low.y()}, hall.high, {hall.low.x(), hall.high.y()}};
  const auto object = pl.new_object();
  const auto& pts = road.points();
  for (int side = 0; side < 4; ++side) {
    const Eigen::Vector2d a = corners[side], b = corners[(side + 1) % 4];
    const double length = (b - a).norm();
    const Eigen::Vector2d dir = (b - a) / length;
    std::vector<double> doors;
    for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
      const Eigen::Vector2d p = pts[i], r = pts[i + 1] - pts[i], q = a, s = b - a;
      const double denom = r.x() * s.y() - r.y() * s.x();
      if (std::abs(denom) < 1e-12) continue;
      const double t = ((q - p).x() * s.y() - (q - p).y() * s.x()) / denom;
      const double u = ((q - p).x() * r.y() - (q - p).y() * r.x()) / denom;
      if (t >= 0 && t <= 1 && u >= 0 && u <= 1) doors.push_back(u * length);
    }
    std::sort(doors.begin(), doors.end());
    const double door_half = pl.road_half() + 1.0;
    double start = 0;
    auto wall = [&](double from, double to, double bottom) {
      if (to - from < 0.2) return;
      const double mid = 0.5 * (from + to);
      const Footprint f{a + mid * dir, {0.5 * (to - from), 0.15}, std::atan2(dir.y(), dir.x())};
      pl.box(out, Category::kWall, 0.35f, object, f, bottom, hall.height);
    };
    for (double door : doors) {
      wall(start, door - door_half, 0);
      wall(std::max(start, door - door_half), std::min(length, door + door_half), 4.5);  // lintel
      start = std::max(start, door + door_half);
    }
    wall(start, length, 0);
  }
  const Eigen::Vector2d centre = 0.5 * (hall.low + hall.high), half = 0.5 * (hall.high - hall.low);
  Footprint roof{centre, half, 0};
  pl.box(out, Category::kRoof, 0.3f, object, roof, hall.height, hall.height + 0.3, false);
  for (double x = hall.low.x() + 10; x < hall.high.x() - 2; x += 12) {
    for (double y = hall.low.y() + 10; y < hall.high.y() - 2; y += 12) {
      const Footprint f{{x, y}, {0.25, 0.25}, 0};
      if (!pl.free(f, pl.road_half() + 0.5)) continue;
      pl.occupy(f);
      pl.box(out, Category::kColumn, 0.4f, pl.new_object(), f, 0, hall.height);
    }
  }
}

Terrain outdoor_terrain(Rng& rng) {
  const double slope = rng.uniform(0.005, 0.02), direction = rng.uniform(0, 2 * kPi);
  std::vector<Terrain::Wave> waves;
  for (int i = 0; i < 2; ++i) {
    const double wavelength = rng.uniform(90, 220), angle = rng.uniform(0, 2 * kPi);
    const double k = 2 * kPi / wavelength;
    waves.push_back(
        {k * std::cos(angle), k * std::sin(angle), rng.uniform(0.2, 0.6), rng.uniform(0, 2 * kPi)});
  }
  return Terrain(0.0, slope * Eigen::Vector2d(std::cos(direction), std::sin(direction)),
                 std::move(waves));
}

}  // namespace

WorldModel build_world(WorldPreset preset, const Path& road, double road_width, int variety,
                       Rng rng) {
  if (variety < 1) fail("simulation.block_variety must be >= 1, got {}", variety);
  WorldModel world;
  world.road_half_width = 0.5 * road_width;
  Rng terrain_rng = rng.derive("terrain");
  Rng template_rng = rng.derive("templates");
  Rng layout_rng = rng.derive("layout");
  const bool indoor = preset == WorldPreset::kWarehouse;
  world.terrain = indoor ? Terrain::flat(0.0) : outdoor_terrain(terrain_rng);
  world.ground = GroundStyle{indoor, world.road_half_width, road, nullptr};
  world.ground.build_field();  // shared by the sessions' worlds
  Placer placer(road, world.terrain, world.road_half_width);

  Hall hall;
  if (indoor) {
    Eigen::Vector2d low = road.points()[0], high = low;
    for (const auto& p : road.points()) {
      low = low.cwiseMin(p);
      high = high.cwiseMax(p);
    }
    hall.low = low - Eigen::Vector2d(6, 6);
    hall.high = Eigen::Vector2d(low.x() + 0.55 * (high.x() - low.x()), high.y() + 6);
    add_hall(placer, world.primitives, road, hall);
  }

  std::vector<Block> outdoor, inside;
  for (int i = 0; i < variety; ++i) {
    outdoor.push_back(indoor ? yard_block(template_rng, world.road_half_width)
                             : outdoor_block(template_rng, world.road_half_width));
    if (indoor) inside.push_back(indoor_block(template_rng, world.road_half_width));
  }
  // Lay blocks along the road; the template of each block is drawn from the few
  // templates, so the same street pattern recurs at different places.
  for (double s = 0; s < road.length();) {
    const bool in_hall = indoor && hall.inside(road.point(s + 10));
    const auto& templates = in_hall ? inside : outdoor;
    const Block& block = templates[layout_rng.uniform_index(templates.size())];
    for (const auto& spec : block.specs) {
      const Spec instance = jitter(spec, layout_rng);
      const double at = s + instance.u;
      if (at > road.length() && !road.closed()) continue;
      if (indoor && hall.inside(road.point(at)) != in_hall) continue;
      place(placer, world.primitives, at, instance, layout_rng);
    }
    s += block.length;
  }
  // Construction reserve: sites in the remaining gaps that changed sessions may build on.
  Rng reserve_rng = rng.derive("reserve");
  for (double s = reserve_rng.uniform(0, 30); s < road.length(); s += reserve_rng.uniform(20, 45)) {
    const int side = reserve_rng.bernoulli(0.5) ? 1 : -1;
    // Indoors a "construction" is a new block-stacked storage area; outdoors a building.
    Spec spec{indoor ? Kind::kContainer : Kind::kBuilding, 0, 0, 0, 0, 0, 0.4f};
    if (indoor) {
      spec.lateral = side * (world.road_half_width + 1.2);
      spec.a = 2.4, spec.b = 1.2, spec.c = reserve_rng.uniform(1.0, 2.2);
    } else {
      const double depth = reserve_rng.uniform(6, 12);
      spec.a = reserve_rng.uniform(6, 12), spec.b = depth, spec.c = reserve_rng.uniform(4, 12);
      spec.lateral =
          side * (world.road_half_width + 3.0 + reserve_rng.uniform(0.5, 3) + 0.5 * depth);
    }
    std::vector<Primitive> site;
    if (place(placer, site, s, spec, reserve_rng)) {
      world.reserve.insert(world.reserve.end(), site.begin(), site.end());
    }
  }
  return world;  // object ids are unique across base and reserve (one Placer numbered both)
}

}  // namespace lidarpr::sim
