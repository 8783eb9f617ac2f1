#include "sim/geometry.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"
#include "sim/terrain.h"

namespace lidarpr::sim {
namespace {

Primitive make(Shape shape, Eigen::Vector3d center, Eigen::Vector3d half, double yaw = 0) {
  Primitive p;
  p.shape = shape;
  p.center = center;
  p.half = half;
  p.yaw = yaw;
  return p;
}

Ray ray(Eigen::Vector3d origin, Eigen::Vector3d direction) {
  return {origin, direction.normalized()};
}

TEST(Geometry, BoxFrontFaceAtKnownDistance) {
  const auto box = make(Shape::kBox, {10, 0, 1}, {0.5, 2, 1});
  const auto hit = intersect(box, ray({0, 0, 1}, {1, 0, 0}), 0, 100);
  ASSERT_TRUE(hit);
  EXPECT_DOUBLE_EQ(hit->t, 9.5);
  EXPECT_TRUE(hit->normal.isApprox(Eigen::Vector3d(-1, 0, 0)));
  EXPECT_FALSE(intersect(box, ray({0, 0, 1}, {1, 0, 0}), 0, 9.0));   // beyond t_max
  EXPECT_FALSE(intersect(box, ray({0, 0, 1}, {-1, 0, 0}), 0, 100));  // behind
  EXPECT_FALSE(intersect(box, ray({0, 0, 3}, {1, 0, 0}), 0, 100));   // above
}

TEST(Geometry, RotatedBoxHitsItsRotatedFace) {
  // A 45-degree box: the ray along +x meets its corner at distance 10 - sqrt(2).
  const auto box = make(Shape::kBox, {10, 0, 0}, {1, 1, 1}, M_PI / 4);
  const auto hit = intersect(box, ray({0, 0, 0}, {1, 0, 0}), 0, 100);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 10 - std::sqrt(2.0), 1e-12);
  // Along +y offset 0.5, the face at 45 degrees: normal has x < 0 and |nx| = |ny|.
  const auto face = intersect(box, ray({0, 0.5, 0}, {1, 0, 0}), 0, 100);
  ASSERT_TRUE(face);
  EXPECT_NEAR(std::abs(face->normal.x()), std::abs(face->normal.y()), 1e-12);
  EXPECT_LT(face->normal.x(), 0);
}

TEST(Geometry, RayFromInsideHitsFarSide) {
  const auto box = make(Shape::kBox, {0, 0, 0}, {2, 2, 2});
  const auto hit = intersect(box, ray({0, 0, 0}, {0, 1, 0}), 0, 100);
  ASSERT_TRUE(hit);
  EXPECT_DOUBLE_EQ(hit->t, 2.0);
}

TEST(Geometry, CylinderSideAndCap) {
  const auto pole = make(Shape::kCylinder, {5, 0, 2}, {0.5, 0.5, 2});
  const auto side = intersect(pole, ray({0, 0, 1}, {1, 0, 0}), 0, 100);
  ASSERT_TRUE(side);
  EXPECT_DOUBLE_EQ(side->t, 4.5);
  EXPECT_TRUE(side->normal.isApprox(Eigen::Vector3d(-1, 0, 0)));
  const auto cap = intersect(pole, ray({5, 0, 10}, {0, 0, -1}), 0, 100);
  ASSERT_TRUE(cap);
  EXPECT_DOUBLE_EQ(cap->t, 6.0);
  EXPECT_TRUE(cap->normal.isApprox(Eigen::Vector3d(0, 0, 1)));
  EXPECT_FALSE(intersect(pole, ray({0, 0, 5}, {1, 0, 0}), 0, 100));  // over the top
}

TEST(Geometry, EllipsoidAlongEachAxis) {
  const auto crown = make(Shape::kEllipsoid, {0, 0, 5}, {2, 3, 1});
  EXPECT_DOUBLE_EQ(intersect(crown, ray({-10, 0, 5}, {1, 0, 0}), 0, 100)->t, 8.0);
  EXPECT_DOUBLE_EQ(intersect(crown, ray({0, -10, 5}, {0, 1, 0}), 0, 100)->t, 7.0);
  EXPECT_DOUBLE_EQ(intersect(crown, ray({0, 0, 0}, {0, 0, 1}), 0, 100)->t, 4.0);
  EXPECT_FALSE(intersect(crown, ray({-10, 0, 6.5}, {1, 0, 0}), 0, 100));
}

TEST(Geometry, BoundsContainRotatedBox) {
  const auto box = make(Shape::kBox, {0, 0, 0}, {2, 1, 1}, M_PI / 2);
  Eigen::Vector3d low, high;
  primitive_bounds(box, low, high);
  EXPECT_NEAR(high.x(), 1.0, 1e-12);
  EXPECT_NEAR(high.y(), 2.0, 1e-12);
}

TEST(Terrain, FlatPlaneIsHitExactly) {
  const auto ground = Terrain::flat(-1.73);
  const Eigen::Vector3d d = Eigen::Vector3d(1, 0.3, -0.2).normalized();
  const auto hit = ground.intersect({{0, 0, 0}, d}, 200);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 1.73 / -d.z(), 1e-12);
  EXPECT_FALSE(ground.intersect({{0, 0, 0}, Eigen::Vector3d(1, 0, 0.01).normalized()}, 1000));
}

TEST(Terrain, UndulatingSurfaceHitLiesOnIt) {
  const Terrain terrain(0.2, {0.02, -0.01}, {{0.05, 0.02, 0.5, 0.3}, {-0.01, 0.04, 0.3, 1.0}});
  Rng rng(7);
  int hits = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d d =
        Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.5, -0.02))
            .normalized();
    const Eigen::Vector3d o(rng.uniform(-50, 50), rng.uniform(-50, 50), 2.0 + terrain.height(0, 0));
    if (o.z() <= terrain.height(o.x(), o.y())) continue;
    const auto hit = terrain.intersect({o, d}, 500);
    if (!hit) continue;
    ++hits;
    const Eigen::Vector3d p = o + hit->t * d;
    EXPECT_NEAR(p.z(), terrain.height(p.x(), p.y()), 1e-6);
    // No earlier crossing: the ray stays above the surface before the hit.
    for (double f = 0.05; f < 1.0; f += 0.05) {
      const Eigen::Vector3d q = o + f * hit->t * d;
      EXPECT_GT(q.z(), terrain.height(q.x(), q.y()) - 1e-6);
    }
  }
  EXPECT_GT(hits, 150);
}

}  // namespace
}  // namespace lidarpr::sim
