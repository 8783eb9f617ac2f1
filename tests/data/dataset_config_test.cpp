#include "data/dataset_config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "config/schema.h"
#include "config/schemas/data_schema.h"
#include "config/value.h"
#include "core/error.h"
#include "data/sensor_model.h"
#include "support/error_matchers.h"

namespace lidarpr::data {
namespace {

using ::testing::HasSubstr;

DatasetConfig bind(const std::string& yaml) {
  return config::bind_config<DatasetConfig>(config::parse_yaml(yaml, "t.yaml"), "t.yaml");
}

std::string error_of(const std::string& yaml) {
  return lidarpr::testing::message_of([&] { bind(yaml); });
}

TEST(DatasetConfig, BindsEveryKey) {
  const auto c = bind(
      "format: nclt\nroot: /data/nclt\nsequences: [2012-01-15, 2012-02-04]\n"
      "sensor: {model: hdl32e, max_range: 80}\n"
      "selection: {first: 10, last: 500, every: 2, min_distance_m: 0.5}\n"
      "nclt_axes: upright\nhelipr: {sensor: Ouster}\n"
      "generic: {scan_format: bin, scans: velodyne, pose_format: kitti, poses: p.txt, "
      "frame_period_s: 0.05}\n"
      "ground_truth: {distance_m: 10, planar: true, exclude_frames: 300, exclude_seconds: 30}\n");
  EXPECT_EQ(c.format, DatasetFormat::kNclt);
  EXPECT_EQ(c.root, "/data/nclt");
  ASSERT_EQ(c.sequences.size(), 2u);
  EXPECT_EQ(c.sequences[1], "2012-02-04");
  EXPECT_EQ(c.sensor.model, "hdl32e");
  EXPECT_EQ(*c.sensor.max_range, 80.0);
  EXPECT_EQ(c.selection.first, 10);
  EXPECT_EQ(*c.selection.last, 500);
  EXPECT_EQ(c.selection.every, 2);
  EXPECT_EQ(c.nclt_axes, NcltAxes::kUpright);
  EXPECT_EQ(c.helipr.sensor, "Ouster");
  EXPECT_EQ(c.generic.scan_format, ScanFormat::kBin);
  EXPECT_EQ(c.generic.pose_format, PoseFormat::kKitti);
  EXPECT_EQ(c.generic.frame_period_s, 0.05);
  EXPECT_EQ(c.ground_truth.distance_m, 10.0);
  EXPECT_TRUE(c.ground_truth.planar);
  EXPECT_EQ(c.ground_truth.exclude_frames, 300);
  // Sequence names stay strings ("00", not 0).
  EXPECT_EQ(bind("sequences: [00, 02]\n").sequences[0], "00");
}

TEST(DatasetConfig, RejectsBadValuesWithKeyAndLocation) {
  EXPECT_THAT(error_of("format: kiti\n"), HasSubstr("did you mean 'kitti'"));
  EXPECT_THAT(error_of("sensor: {model: hdl65}\n"), HasSubstr("sensor.model"));
  EXPECT_THAT(error_of("selection: {every: 0}\n"), HasSubstr("selection.every"));
  EXPECT_THAT(error_of("selection: {first: 5, last: 2}\n"), HasSubstr("a frame id >= first"));
  EXPECT_THAT(error_of("sensor: {fov_up_deg: 3}\n"), HasSubstr("given together"));
  EXPECT_THAT(
      error_of("sensor: {elevations_deg: [1, 2], rings: 2, fov_up_deg: 3, fov_down_deg: 1}\n"),
      HasSubstr("not both"));
  EXPECT_THAT(error_of("ground_truth: {distance_m: 0}\n"), HasSubstr("ground_truth.distance_m"));
  EXPECT_THAT(error_of("helipr: {sensor: Aeva}\n"), HasSubstr("one of Velodyne, Ouster"));
  EXPECT_THAT(error_of("nclt_axes: flipped\n"), HasSubstr("one of paper, upright, raw"));
  EXPECT_THAT(error_of("ground_truth: {distance_m: 5}\nfoo: 1\n"), HasSubstr("t.yaml:2"));
}

TEST(SensorFromConfig, PresetsCustomTablesAndOverrides) {
  SensorConfig c;
  EXPECT_EQ(sensor_model_from_config(c, "hdl64e").rings(), 64);
  EXPECT_NEAR(sensor_model_from_config(c, "hdl64e").fov_down_deg(), -24.8, 1e-12);
  c.model = "vlp16";
  c.max_range = 50;
  auto m = sensor_model_from_config(c, "hdl64e");
  EXPECT_EQ(m.rings(), 16);
  EXPECT_EQ(m.max_range, 50.0);
  c = {};
  c.elevations_deg = {2, 0, -2};
  m = sensor_model_from_config(c, "");
  EXPECT_EQ(m.name, "custom");
  EXPECT_EQ(m.rows_top_down(), (std::vector<int>{0, 1, 2}));
  c = {};
  c.fov_up_deg = 10;
  c.fov_down_deg = -10;
  c.rings = 5;
  m = sensor_model_from_config(c, "");
  EXPECT_EQ(m.rings(), 5);
  EXPECT_NEAR(m.elevations_deg[1], 5.0, 1e-12);
  c = {};
  try {
    sensor_model_from_config(c, "");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("set dataset.sensor.model"));
  }
  c.model = "hdl64e";
  c.min_range = 200;
  EXPECT_THROW(sensor_model_from_config(c, ""), Error);
}

}  // namespace
}  // namespace lidarpr::data
