#include "train/point_perturbation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/rng.h"
#include "synthetic.h"
#include "train/epoch_plan.h"

namespace lidarpr::train {
namespace {

using ::testing::HasSubstr;

data::Scan grid_scan(std::size_t count) {
  data::Scan scan;
  for (std::size_t i = 0; i < count; ++i) {
    scan.points.push_back({static_cast<float>(i % 100), static_cast<float>(i / 100), 1.0f, 0.5f});
    scan.ring.push_back(static_cast<std::uint16_t>(i % 64));
    scan.time.push_back(static_cast<float>(i) * 1e-6f);
  }
  return scan;
}

TEST(PointPerturbation, DropsTheRequestedShareAndKeepsRingsAndTimesAligned) {
  const auto scan = grid_scan(100000);
  const auto out = perturb_points(scan, {0.3, 0.0, 11});
  EXPECT_NEAR(static_cast<double>(out.size()) / 100000.0, 0.7, 0.01);
  ASSERT_EQ(out.ring.size(), out.size());
  ASSERT_EQ(out.time.size(), out.size());
  for (std::size_t i = 0; i < out.size(); i += 997) {
    // Undropped points are unmoved, and their ring and time are their own.
    const auto original = static_cast<std::size_t>(std::lround(out.time[i] * 1e6));
    EXPECT_EQ(out.points[i].x, scan.points[original].x);
    EXPECT_EQ(out.points[i].y, scan.points[original].y);
    EXPECT_EQ(out.ring[i], scan.ring[original]);
  }
}

TEST(PointPerturbation, JitterHasTheRequestedSpreadAndTheSeedDecides) {
  const auto scan = grid_scan(50000);
  const auto out = perturb_points(scan, {0.0, 0.05, 12});
  ASSERT_EQ(out.size(), scan.size());
  double sum = 0.0, sum2 = 0.0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const double dz = out.points[i].z - scan.points[i].z;
    sum += dz;
    sum2 += dz * dz;
    EXPECT_EQ(out.points[i].intensity, scan.points[i].intensity);
  }
  const double n = static_cast<double>(out.size());
  EXPECT_NEAR(sum / n, 0.0, 0.002);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.05, 0.002);
  const auto again = perturb_points(scan, {0.0, 0.05, 12});
  const auto other = perturb_points(scan, {0.0, 0.05, 13});
  EXPECT_EQ(again.points[777].x, out.points[777].x);
  EXPECT_NE(other.points[777].x, out.points[777].x);
}

TEST(PointPerturbation, EpochPlanSeedsOnlyTheAugmentedImagesAndOnlyWhenOn) {
  const auto pool = testing::loop_frames(2, 100, 40.0);
  const TupleSampler sampler(pool, testing::tuples_excluding(20));
  AugmentConfig augment;
  Rng off_rng(3);
  const EpochPlan off = plan_epoch(sampler, MiningState{}, augment, 0, off_rng);
  for (const auto& image : off.step_images(0, 6)) EXPECT_FALSE(image.points.active());

  augment.point_dropout = 0.2;
  augment.point_jitter_m = 0.03;
  Rng on_rng(3);
  const EpochPlan on = plan_epoch(sampler, MiningState{}, augment, 0, on_rng);
  const auto images = on.step_images(0, 6);
  for (std::size_t i = 0; i < images.size(); ++i) {
    const bool anchor = i % 12 == 0;
    EXPECT_EQ(images[i].points.active(), anchor) << i;
    if (anchor) {
      EXPECT_EQ(images[i].points.dropout, 0.2);
      EXPECT_EQ(images[i].points.jitter_m, 0.03);
      EXPECT_NE(images[i].points.seed, 0u);
    }
  }
  EXPECT_NE(images[0].points.seed, images[12].points.seed);
  augment.rotate_all = true;
  Rng all_rng(3);
  for (const auto& image :
       plan_epoch(sampler, MiningState{}, augment, 0, all_rng).step_images(0, 6)) {
    EXPECT_TRUE(image.points.active());
  }
}

TEST(PointPerturbation, SourcesWithoutScansRefuseIt) {
  const auto frames = testing::loop_frames(1, 10, 40.0);
  const testing::BlobSource source(frames, {1, 8, 8}, 5);
  std::vector<float> out(64);
  source.read_perturbed(0, 0.0, {}, out.data());  // inactive: a plain read
  try {
    source.read_perturbed(0, 0.0, {0.1, 0.0, 1}, out.data());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("train.augment.point_dropout / point_jitter_m need the scans"));
  }
}

}  // namespace
}  // namespace lidarpr::train
