#include "sim/lidar.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "core/error.h"
#include "core/rng.h"
#include "data/sensor_model.h"
#include "sim/world.h"

namespace lidarpr::sim {
namespace {

SensorNoiseConfig no_noise() {
  SensorNoiseConfig noise;
  noise.range_noise = 0;
  noise.dropout = 0;
  noise.surface_relief = false;
  return noise;
}

Eigen::Isometry3d at_height(double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0, 0, z);
  return T;
}

Primitive box(Eigen::Vector3d center, Eigen::Vector3d half, float reflectivity = 0.5f) {
  Primitive p;
  p.center = center;
  p.half = half;
  p.reflectivity = reflectivity;
  return p;
}

TEST(Lidar, PlaneAtKnownHeightGivesExactRanges) {
  const World world(Terrain::flat(0.0), GroundStyle{}, {});
  const auto model = data::sensor_model_preset("hdl64e");
  const LidarSimulator lidar(model, no_noise());
  Rng rng(1);
  const auto scan = lidar.scan(world, at_height(1.73), rng);
  ASSERT_FALSE(scan.empty());
  std::set<int> rings;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const auto& p = scan.points[i];
    const double elevation = model.elevations_deg[scan.ring[i]] * M_PI / 180.0;
    ASSERT_LT(elevation, 0) << "upward beams cannot hit the ground";
    const double range = std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z);
    EXPECT_NEAR(range, 1.73 / std::sin(-elevation), 1e-4);
    EXPECT_NEAR(p.z, -1.73, 1e-4);
    rings.insert(scan.ring[i]);
  }
  // Every downward beam whose ground range is within 120 m: 1.73/sin(e) <= 120 -> e <= -0.83 deg.
  int expected = 0;
  for (double e : model.elevations_deg)
    expected += 1.73 / std::sin(-e * M_PI / 180) <= 120.0 && e < 0;
  EXPECT_EQ(static_cast<int>(rings.size()), expected);
  EXPECT_EQ(scan.size(), static_cast<std::size_t>(expected) * 2000);
}

TEST(Lidar, BoxAtKnownDistanceAndOcclusion) {
  // A wall 20 m ahead, and a small box 10 m ahead hiding part of it.
  std::vector<Primitive> primitives{box({20.5, 0, 0}, {0.5, 30, 10}),
                                    box({10.5, 0, 0}, {0.5, 1, 1}, 0.9f)};
  const World world(Terrain::flat(-100.0), GroundStyle{}, primitives);
  const LidarSimulator lidar(data::sensor_model_preset("vlp16"), no_noise());
  Rng rng(1);
  std::vector<std::int32_t> ids;
  const auto scan = lidar.scan(world, Eigen::Isometry3d::Identity(), rng, nullptr, &ids);
  int wall = 0, occluder = 0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const auto& p = scan.points[i];
    if (p.x <= 0) continue;
    const double a = std::atan2(p.y, p.x), e = std::atan2(p.z, std::hypot(p.x, p.y));
    // Rays through the front face of the occluder: |y/x| < 1/10, |z/x| < 1/10.
    const bool behind_occluder =
        std::abs(std::tan(a)) < 0.1 - 1e-6 && std::abs(std::tan(e)) / std::cos(a) < 0.1 - 1e-6;
    if (behind_occluder) {
      EXPECT_EQ(ids[i], 1);
      EXPECT_NEAR(p.x, 10.0, 1e-5);
      ++occluder;
    } else if (std::abs(std::tan(a)) > 0.1 + 1e-3 ||
               std::abs(std::tan(e)) / std::cos(a) > 0.1 + 1e-3) {
      if (std::abs(std::tan(a)) < 1.0) {  // within the wall's extent
        EXPECT_EQ(ids[i], 0);
        EXPECT_NEAR(p.x, 20.0, 1e-5);
        ++wall;
      }
    }
  }
  EXPECT_GT(occluder, 20);
  EXPECT_GT(wall, 1000);
}

TEST(Lidar, BeamElevationsMatchTheTableAndMetadataIsComplete) {
  const World world(Terrain::flat(0.0), GroundStyle{},
                    {box({0, 0, 5}, {30, 30, 0.1})});  // a ceiling
  for (const std::string name : {"hdl64e", "hdl32e", "vlp16", "xt32"}) {
    const auto model = data::sensor_model_preset(name);
    SensorNoiseConfig noise;  // with range noise: elevation must still hold exactly
    noise.dropout = 0;
    const LidarSimulator lidar(model, noise);
    Rng rng(3);
    const auto scan = lidar.scan(world, at_height(1.5), rng);
    ASSERT_EQ(scan.ring.size(), scan.size());
    ASSERT_EQ(scan.time.size(), scan.size());
    for (std::size_t i = 0; i < scan.size(); i += 7) {
      const auto& p = scan.points[i];
      const double elevation = std::atan2(p.z, std::hypot(p.x, p.y)) * 180 / M_PI;
      ASSERT_NEAR(elevation, model.elevations_deg[scan.ring[i]], 1e-3) << name << " point " << i;
      ASSERT_GE(scan.time[i], 0.0f);
      ASSERT_LT(scan.time[i], 0.1f);
    }
    // Stored laser by laser from the highest beam down.
    for (std::size_t i = 1; i < scan.size(); ++i) {
      ASSERT_LE(model.elevations_deg[scan.ring[i]], model.elevations_deg[scan.ring[i - 1]]) << name;
    }
    EXPECT_EQ(scan.ring.back(), model.rows_top_down().back()) << name;
  }
}

TEST(Lidar, NoiseAndDropoutAreSeededAndPlausible) {
  const World world(Terrain::flat(0.0), GroundStyle{}, {});
  SensorNoiseConfig noise;
  noise.range_noise = 0.05;
  noise.dropout = 0.1;
  const LidarSimulator lidar(data::sensor_model_preset("vlp16"), noise);
  Rng a(5), b(5), c(6);
  const auto s1 = lidar.scan(world, at_height(1.73), a);
  const auto s2 = lidar.scan(world, at_height(1.73), b);
  const auto s3 = lidar.scan(world, at_height(1.73), c);
  ASSERT_EQ(s1.size(), s2.size());
  EXPECT_EQ(0, std::memcmp(s1.points.data(), s2.points.data(), s1.size() * sizeof(data::Point)));
  EXPECT_NE(s1.size(), s3.size());
  // 8 downward VLP-16 beams x 2000 firings, 10 % dropped near, up to 30 % far away.
  EXPECT_LT(s1.size(), 8 * 2000 * 0.93);
  EXPECT_GT(s1.size(), 8 * 2000 * 0.70);
  double sum = 0, sum2 = 0;
  for (const auto& p : s1.points) {
    const double e = p.z + 1.73;  // vertical error = range error * sin(elevation)
    sum += e;
    sum2 += e * e;
  }
  EXPECT_NEAR(sum / s1.size(), 0.0, 0.003);
  EXPECT_GT(std::sqrt(sum2 / s1.size()), 0.003);
}

TEST(Lidar, IntensityFollowsReflectivityIncidenceAndRange) {
  // The documented model, written out: r * (0.45 + 0.55 cos) * exp(-d / 50) * (1 - exp(-(d
  // / 2.5)^2)).
  const auto expected = [](double r, double c, double d) {
    return r * (0.45 + 0.55 * c) * std::exp(-d / 50.0) * (1.0 - std::exp(-(d / 2.5) * (d / 2.5)));
  };
  EXPECT_NEAR(LidarSimulator::intensity(0.5f, 1.0, 10.0), expected(0.5, 1.0, 10.0), 1e-6);
  EXPECT_NEAR(LidarSimulator::intensity(0.8f, 0.3, 1.5), expected(0.8, 0.3, 1.5), 1e-6);
  EXPECT_NEAR(LidarSimulator::intensity(0.5f, 0.0, 30.0), 0.45 * 0.5 * std::exp(-30.0 / 50.0),
              1e-6);
  EXPECT_FLOAT_EQ(LidarSimulator::intensity(0.5f, 1.0, 0.0), 0.0f);  // near-field loss
  EXPECT_LT(LidarSimulator::intensity(0.5f, 0.2, 10.0), LidarSimulator::intensity(0.5f, 1.0, 10.0));
  EXPECT_LT(LidarSimulator::intensity(0.5f, 1.0, 80.0), LidarSimulator::intensity(0.5f, 1.0, 10.0));
  EXPECT_LT(LidarSimulator::intensity(0.1f, 1.0, 10.0), LidarSimulator::intensity(0.9f, 1.0, 10.0));
}

TEST(Lidar, WeakReadingsComeOutAsZeroAsOnKitti) {
  // Dark ground out to 120 m: near and far returns are weak. A reading is 0 or at least the
  // detection floor (0.08), never in between, and the far ones are mostly 0.
  const World world(Terrain::flat(0.0), GroundStyle{}, {});
  const LidarSimulator lidar(data::sensor_model_preset("hdl64e"), no_noise());
  Rng rng(3);
  const auto scan = lidar.scan(world, at_height(1.73), rng);
  std::size_t zeros = 0, far = 0, far_zeros = 0;
  for (const auto& p : scan.points) {
    EXPECT_TRUE(p.intensity == 0.0f || p.intensity >= 0.08f) << p.intensity;
    zeros += p.intensity == 0.0f;
    if (std::hypot(p.x, p.y) > 60) {
      ++far;
      far_zeros += p.intensity == 0.0f;
    }
  }
  EXPECT_GT(zeros, scan.size() / 20);
  ASSERT_GT(far, 100u);
  EXPECT_GT(far_zeros, far / 2);
}

TEST(Lidar, RejectsBrokenSensorModels) {
  data::SensorModel empty;
  empty.name = "empty";
  try {
    LidarSimulator lidar(empty, SensorNoiseConfig{});
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("'empty' has no beams"));
  }
  auto model = data::sensor_model_preset("vlp16");
  model.azimuth_samples = 0;
  EXPECT_THROW(LidarSimulator(model, SensorNoiseConfig{}), Error);
}

}  // namespace
}  // namespace lidarpr::sim
