#include "sim/world.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "core/rng.h"
#include "sim/trajectory.h"
#include "sim/world_builder.h"

namespace lidarpr::sim {
namespace {

// Reference: every primitive tested, no grid.
std::optional<Hit> brute_force(const World& world, const Ray& ray, double t_max) {
  std::optional<Hit> best;
  double best_t = t_max;
  if (auto g = world.terrain().intersect(ray, best_t)) {
    best_t = g->t;
    best = Hit{g->t, g->normal, 0, 0, World::kGround};
  }
  for (std::size_t i = 0; i < world.primitives().size(); ++i) {
    if (auto h = intersect(world.primitives()[i], ray, 1e-6, best_t)) {
      best_t = h->t;
      best = Hit{h->t, h->normal, 0, 0, static_cast<std::int32_t>(i)};
    }
  }
  return best;
}

TEST(World, GridTraversalMatchesBruteForce) {
  TrajectoryConfig config;
  config.length = 400;
  const auto base = make_base_trajectory(config, Rng(3));
  const auto model = build_world(WorldPreset::kOutdoor, base.road, 7.0, 3, Rng(4));
  const World world(model.terrain, model.ground, model.primitives);
  ASSERT_GT(world.primitives().size(), 200u);
  Rng rng(11);
  int agree = 0, hits = 0;
  for (int i = 0; i < 4000; ++i) {
    const Eigen::Vector2d xy = base.road.point(rng.uniform(0, base.road.length()));
    const Eigen::Vector3d origin(xy.x(), xy.y(),
                                 model.terrain.height(xy.x(), xy.y()) + rng.uniform(0.5, 6.0));
    const Eigen::Vector3d d =
        Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.4, 0.3))
            .normalized();
    const Ray ray{origin, d};
    const auto fast = world.cast(ray, 120.0);
    const auto slow = brute_force(world, ray, 120.0);
    ASSERT_EQ(fast.has_value(), slow.has_value()) << "ray " << i;
    if (!fast) continue;
    ++hits;
    EXPECT_NEAR(fast->t, slow->t, 1e-9) << "ray " << i;
    agree += fast->primitive == slow->primitive;
  }
  EXPECT_GT(hits, 3500);
  EXPECT_EQ(agree, hits);
}

TEST(World, VerticalAndAxisAlignedRaysWalkTheGrid) {
  Primitive roof;
  roof.center = {0, 0, 10};
  roof.half = {20, 20, 0.5};
  Primitive wall;
  wall.center = {30, 0, 5};
  wall.half = {0.5, 40, 5};
  const World world(Terrain::flat(0), GroundStyle{}, {roof, wall});
  EXPECT_NEAR(world.cast({{0, 0, 2}, {0, 0, 1}}, 100)->t, 7.5, 1e-12);
  EXPECT_NEAR(world.cast({{0, 0, 2}, {0, 0, -1}}, 100)->t, 2.0, 1e-12);
  EXPECT_NEAR(world.cast({{0, 0, 2}, {1, 0, 0}}, 100)->t, 29.5, 1e-12);
  EXPECT_EQ(world.cast({{0, 0, 2}, {1, 0, 0}}, 100)->primitive, 1);
  EXPECT_FALSE(world.cast({{0, 0, 2}, {-1, 0, 0}}, 100));
}

TEST(World, GroundIsPaintedLikeARoad) {
  TrajectoryConfig config;
  config.length = 300;
  const auto base = make_base_trajectory(config, Rng(3));
  const World world(Terrain::flat(0), GroundStyle{false, 3.5, base.road, nullptr}, {});
  const Eigen::Vector2d p = base.road.point(40);
  const double h = base.road.heading(40);
  const Eigen::Vector2d left(-std::sin(h), std::cos(h));
  const Eigen::Vector2d lane = p + 1.5 * left, sidewalk = p + 5.0 * left;
  EXPECT_FLOAT_EQ(world.ground_reflectivity(lane.x(), lane.y()), 0.1f);
  EXPECT_FLOAT_EQ(world.ground_reflectivity(sidewalk.x(), sidewalk.y()), 0.32f);
}

TEST(WorldBuilder, ObjectsStayOffTheRoadAndFollowIt) {
  for (auto shape :
       {TrajectoryShape::kLoop, TrajectoryShape::kFigureEight, TrajectoryShape::kOutAndBack}) {
    TrajectoryConfig config;
    config.shape = shape;
    config.length = 500;
    const auto base = make_base_trajectory(config, Rng(5));
    for (auto preset : {WorldPreset::kOutdoor, WorldPreset::kWarehouse}) {
      const auto model = build_world(preset, base.road, 7.0, 4, Rng(6));
      std::size_t counted = 0;
      for (const auto& p : model.primitives) {
        if (p.category == Category::kRoof || p.category == Category::kWall) continue;
        // Only parked objects may stand in the road, and only at its edge.
        const double d = base.road.nearest(p.center.head<2>(), 11.0).distance;
        if (p.category == Category::kParked && preset == WorldPreset::kOutdoor) {
          EXPECT_GT(d, 3.5 - 2.2);
        }
        if (p.category == Category::kBuilding || p.category == Category::kTrunk) {
          EXPECT_GT(d, 3.5) << int(shape);
        }
        ++counted;
      }
      EXPECT_GT(counted, 100u) << "shape " << int(shape) << " preset " << int(preset);
    }
  }
}

TEST(WorldBuilder, SameSeedSameWorldOtherSeedOtherWorld) {
  TrajectoryConfig config;
  const auto base = make_base_trajectory(config, Rng(5));
  const auto a = build_world(WorldPreset::kOutdoor, base.road, 7.0, 4, Rng(6));
  const auto b = build_world(WorldPreset::kOutdoor, base.road, 7.0, 4, Rng(6));
  const auto c = build_world(WorldPreset::kOutdoor, base.road, 7.0, 4, Rng(7));
  ASSERT_EQ(a.primitives.size(), b.primitives.size());
  for (std::size_t i = 0; i < a.primitives.size(); ++i) {
    ASSERT_EQ(a.primitives[i].center, b.primitives[i].center);
    ASSERT_EQ(a.primitives[i].half, b.primitives[i].half);
  }
  EXPECT_NE(a.primitives.size(), c.primitives.size());
  // A world has every kind of outdoor object.
  std::set<Category> kinds;
  for (const auto& p : a.primitives) kinds.insert(p.category);
  for (auto k : {Category::kBuilding, Category::kTrunk, Category::kCrown, Category::kPole,
                 Category::kParked}) {
    EXPECT_TRUE(kinds.count(k)) << int(k);
  }
}

}  // namespace
}  // namespace lidarpr::sim
