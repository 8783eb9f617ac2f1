// Position-fixed surface detail and leaf volumes: the properties the simulator relies on.
#include "sim/surface.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"
#include "sim/geometry.h"

namespace lidarpr::sim {
namespace {

TEST(Surface, ValueNoiseIsBoundedSmoothAndFixedByPosition) {
  Rng rng(3);
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d p(rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-3, 3));
    const double v = value_noise(p, 0.3, 11);
    EXPECT_GE(v, -1.0);
    EXPECT_LE(v, 1.0);
    EXPECT_EQ(v, value_noise(p, 0.3, 11));  // the same place, the same value
    // Smooth: 1 mm away changes it by far less than the full range (trilinear with fade:
    // slope at most 1.5 per lattice step per axis, times 2 for the [-1, 1] span).
    EXPECT_LT(std::abs(value_noise(p + Eigen::Vector3d(0.001, 0, 0), 0.3, 11) - v),
              3.0 * 0.001 / 0.3 + 1e-12);
  }
  // At a lattice point the noise is that point's hashed value.
  EXPECT_DOUBLE_EQ(value_noise(Eigen::Vector3d(0.6, -0.3, 0.9), 0.3, 5),
                   2.0 * unit_interval(lattice_hash(5, 2, -1, 3)) - 1.0);
}

TEST(Surface, ReliefMovesAlongTheRayByAtMostRoughnessOverTheFlooredCosine) {
  const Eigen::Vector3d hit(3.2, -1.1, 0.4);
  EXPECT_EQ(rough_range(hit, 12.0, 0.8, 0.0f), 12.0);
  Rng rng(4);
  bool moved = false;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p(rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-2, 2));
    const double c = rng.uniform(0.0, 1.0);
    const double r = rough_range(p, 10.0, c, 0.03f);
    EXPECT_LE(std::abs(r - 10.0), 0.03 / std::max(c, 0.3) + 1e-9);
    moved = moved || std::abs(r - 10.0) > 1e-4;
  }
  EXPECT_TRUE(moved);
}

TEST(Surface, TextureStaysWithinFifteenPercentOfTheReflectivity) {
  Rng rng(5);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p(rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-2, 2));
    const float t = textured_reflectivity(p, 0.5f);
    EXPECT_GE(t, 0.5f * 0.85f - 1e-6f);
    EXPECT_LE(t, 0.5f * 1.15f + 1e-6f);
  }
  EXPECT_LE(textured_reflectivity(Eigen::Vector3d(1, 2, 3), 1.0f), 1.0f);  // clamped
}

TEST(LeafVolume, HitsLieInsideTheShapeAndDoNotDependOnTheRangeLimit) {
  Primitive hedge;
  hedge.shape = Shape::kBox;
  hedge.center = Eigen::Vector3d(10, 0, 1);
  hedge.half = Eigen::Vector3d(0.5, 4, 1);
  hedge.yaw = 0.3;
  hedge.grain = 0.2f;
  hedge.fill = 0.5f;
  hedge.object = 17;
  Rng rng(6);
  int hits = 0, deep = 0;
  for (int i = 0; i < 3000; ++i) {
    const Ray ray{
        Eigen::Vector3d(0, 0, 1),
        Eigen::Vector3d(1, rng.uniform(-0.35, 0.35), rng.uniform(-0.08, 0.08)).normalized()};
    const auto hit = intersect(hedge, ray, 1e-6, 100.0);
    const auto solid = [&] {
      Primitive box = hedge;
      box.grain = 0;
      return intersect(box, ray, 1e-6, 100.0);
    }();
    if (!hit) continue;
    ++hits;
    ASSERT_TRUE(solid.has_value());      // a leaf is only where the shape is
    EXPECT_GE(hit->t, solid->t - 1e-9);  // and never in front of its surface
    deep += hit->t > solid->t + 0.3;
    EXPECT_NEAR(hit->normal.norm(), 1.0, 1e-9);
    // The same leaf whatever limit the caller sets beyond it (a grid walk tests a volume
    // with a shrinking limit).
    const auto limited = intersect(hedge, ray, 1e-6, hit->t + 1e-6);
    ASSERT_TRUE(limited.has_value());
    EXPECT_DOUBLE_EQ(limited->t, hit->t);
  }
  EXPECT_GT(hits, 1000);
  EXPECT_GT(deep, 50);  // beams go into the volume, not only onto its face
}

}  // namespace
}  // namespace lidarpr::sim
