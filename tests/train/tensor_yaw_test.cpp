#include "train/tensor_yaw.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "data/sensor_model.h"
#include "projection/preprocess.h"
#include "projection/projection_test_util.h"
#include "projection/projector.h"

namespace lidarpr::train {
namespace {

using projection::ProjectionKind;

std::vector<float> turned(const std::vector<float>& in, const ImageShape& shape, TensorYaw yaw,
                          int turn) {
  std::vector<float> out(in.size(), -1.0f);
  turn_image(in.data(), shape, yaw, turn, out.data());
  return out;
}

TEST(TensorYaw, EachProjectionTurnsAsItsGeometryAllows) {
  EXPECT_EQ(tensor_yaw_of(ProjectionKind::kRange, {3, 32, 256}), TensorYaw::kColumnRoll);
  EXPECT_EQ(tensor_yaw_of(ProjectionKind::kPolar, {3, 128, 64}), TensorYaw::kColumnRoll);
  EXPECT_EQ(tensor_yaw_of(ProjectionKind::kBev, {3, 128, 128}), TensorYaw::kQuarterTurn);
  EXPECT_EQ(tensor_yaw_of(ProjectionKind::kBev, {3, 64, 128}), TensorYaw::kNone);
  EXPECT_EQ(tensor_yaw_of(ProjectionKind::kFront, {3, 32, 128}), TensorYaw::kNone);
}

TEST(TensorYaw, QuarterTurnsAreCounterClockwiseOnScreen) {
  // Written out by hand: 1 2 3 / 4 5 6 / 7 8 9 turned a quarter counter-clockwise.
  const ImageShape shape{1, 3, 3};
  const std::vector<float> in = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  EXPECT_EQ(turned(in, shape, TensorYaw::kQuarterTurn, 1),
            (std::vector<float>{3, 6, 9, 2, 5, 8, 1, 4, 7}));
  EXPECT_EQ(turned(in, shape, TensorYaw::kQuarterTurn, 2),
            (std::vector<float>{9, 8, 7, 6, 5, 4, 3, 2, 1}));
  EXPECT_EQ(turned(in, shape, TensorYaw::kQuarterTurn, 3),
            (std::vector<float>{7, 4, 1, 8, 5, 2, 9, 6, 3}));
  EXPECT_EQ(turned(in, shape, TensorYaw::kQuarterTurn, 4), in);
  EXPECT_EQ(turned(in, shape, TensorYaw::kQuarterTurn, -1),
            turned(in, shape, TensorYaw::kQuarterTurn, 3));
  // Every channel turns alike.
  const ImageShape two{2, 3, 3};
  std::vector<float> both(in);
  for (const float v : in) both.push_back(10 * v);
  const auto out = turned(both, two, TensorYaw::kQuarterTurn, 1);
  EXPECT_EQ(out[9], 30.0f);
  EXPECT_EQ(out[17], 70.0f);
  EXPECT_EQ(turned(in, shape, TensorYaw::kNone, 1), in);
}

TEST(TensorYaw, ColumnRollIsProjectionsRollColumns) {
  const ImageShape shape{2, 3, 7};
  projection::Image image(shape.channels, shape.height, shape.width);
  std::iota(image.data.begin(), image.data.end(), 0.0f);
  for (const int shift : {0, 1, 3, 6, 7, 9, -2}) {
    EXPECT_EQ(turned(image.data, shape, TensorYaw::kColumnRoll, shift),
              projection::roll_columns(image, shift).data)
        << "shift " << shift;
  }
}

// Share of the pixels occupied in either image that agree, with `b` read `dy` rows and
// `dx` columns on (pixels moved off the grid do not count).
double fraction_equal(const projection::Image& a, const std::vector<float>& b, int dy = 0,
                      int dx = 0) {
  std::size_t same = 0, used = 0;
  for (int c = 0; c < a.channels; ++c) {
    for (int y = 0; y < a.height; ++y) {
      for (int x = 0; x < a.width; ++x) {
        const int by = y + dy, bx = x + dx;
        if (by < 0 || bx < 0 || by >= a.height || bx >= a.width) continue;
        const float va = a.plane(c)[y * a.width + x];
        const float vb = b[(static_cast<std::size_t>(c) * a.height + by) * a.width + bx];
        if (va == 0 && vb == 0) continue;
        ++used;
        same += std::abs(va - vb) < 1e-6f;
      }
    }
  }
  return used == 0 ? 0.0 : static_cast<double>(same) / static_cast<double>(used);
}

// A quarter turn of a square BEV tensor is the scan re-projected under a 90-degree yaw: the
// same pixels for a fixed extent; for the paper's per-scan extent (each axis scaled by the
// scan's min/max onto [0, size - 1], truncated) the same pixels up to one row or column,
// as truncation rounds the other way once an axis flips.
TEST(TensorYaw, QuarterTurnOfBevIsTheScanReprojectedUnderAQuarterYaw) {
  const auto sensor = data::sensor_model_preset("hdl64e");
  const auto scan = projection::preprocess(projection::test::random_scan(8, 30000),
                                           projection::PreprocessConfig{}, sensor, true);
  for (const auto extent : {projection::Extent::kFixed, projection::Extent::kPerScan}) {
    projection::ProjectionConfig config;
    config.bev.extent = extent;
    config.bev.height = config.bev.width = 64;
    const projection::Projector bev(ProjectionKind::kBev, config, sensor);
    const auto image = bev.project(scan);
    const ImageShape shape{image.channels, image.height, image.width};
    ASSERT_EQ(tensor_yaw_of(ProjectionKind::kBev, shape), TensorYaw::kQuarterTurn);
    const int slack = extent == projection::Extent::kFixed ? 0 : 1;
    for (const int quarters : {1, 2, 3}) {
      const auto reprojected = bev.project(scan, quarters * M_PI / 2);
      const auto mine = turned(image.data, shape, TensorYaw::kQuarterTurn, quarters);
      double best = 0.0;
      for (int dy = -slack; dy <= slack; ++dy) {
        for (int dx = -slack; dx <= slack; ++dx) {
          best = std::max(best, fraction_equal(reprojected, mine, dy, dx));
        }
      }
      EXPECT_GT(best, 0.99) << "extent " << (slack == 0 ? "fixed" : "per-scan") << ", " << quarters
                            << " quarter turns";
      if (quarters != 2) {  // a turn the other way is another image
        EXPECT_LT(fraction_equal(bev.project(scan, -quarters * M_PI / 2), mine), 0.5);
      }
    }
  }
}

TEST(TensorYaw, RandomTurnsCoverTheirRange) {
  Rng rng(3);
  const ImageShape shape{1, 4, 8};
  std::vector<int> rolls(8, 0), quarters(4, 0);
  for (int i = 0; i < 400; ++i) {
    ++rolls.at(static_cast<std::size_t>(random_turn(TensorYaw::kColumnRoll, shape, rng)));
    ++quarters.at(static_cast<std::size_t>(random_turn(TensorYaw::kQuarterTurn, shape, rng)));
    EXPECT_EQ(random_turn(TensorYaw::kNone, shape, rng), 0);
  }
  for (const int count : rolls) EXPECT_GT(count, 20);
  for (const int count : quarters) EXPECT_GT(count, 50);
}

}  // namespace
}  // namespace lidarpr::train
