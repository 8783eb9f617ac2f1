// Written files read back with the data module's readers give the same points and poses.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "data/open_sequence.h"
#include "data/scan_readers.h"
#include "sim/dataset_writer.h"
#include "sim/simulator.h"
#include "support/test_support.h"

namespace lidarpr::sim {
namespace {

namespace fs = std::filesystem;

struct FormatCase {
  const char* name;
  DatasetFormat format;
  data::DatasetFormat reader;
  const char* sensor;
  const char* session;
  double point_tolerance;  // NCLT stores 5 mm steps
};

class RoundTrip : public ::testing::TestWithParam<FormatCase> {};

TEST_P(RoundTrip, ReadersSeeWhatWasSimulated) {
  const auto& c = GetParam();
  testing::TempDir dir;
  SimulationConfig config;
  config.format = c.format;
  config.root = (dir / "dataset").string();
  config.sensor = c.sensor;
  config.threads = 2;
  config.trajectory.length = 200;
  config.trajectory.laps = 1;
  config.trajectory.frame_distance = 25;
  config.sessions = {SessionConfig{c.session, false, 0.0, 0.0, true, true, true, 1.0}};
  const Simulation sim(config, 5);
  sim.write();
  const auto& frames = sim.sessions()[0].frames;

  data::DatasetConfig dataset;
  dataset.format = c.reader;
  dataset.root = config.root;
  dataset.sequences = {c.session};
  if (c.format == DatasetFormat::kNclt) dataset.nclt_axes = data::NcltAxes::kUpright;
  if (c.format == DatasetFormat::kGeneric) dataset.sensor.model = c.sensor;
  const auto sequence = data::open_sequence(dataset, c.session);
  ASSERT_EQ(sequence->size(), frames.size());
  ASSERT_TRUE(sequence->has_poses());

  // NCLT's world is NED: the simulator's z-up world turned by pi about x.
  Eigen::Isometry3d world_to_reader = Eigen::Isometry3d::Identity();
  if (c.format == DatasetFormat::kNclt)
    world_to_reader.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const Eigen::Isometry3d expected = world_to_reader * frames[i].T_world_sensor;
    const auto& got = sequence->frame(i).T_world_sensor;
    EXPECT_TRUE(got.matrix().isApprox(expected.matrix(), 1e-6)) << c.name << " frame " << i << "\n"
                                                                << got.matrix() << "\nvs\n"
                                                                << expected.matrix();
    if (c.format == DatasetFormat::kKitti || c.format == DatasetFormat::kGeneric) {
      EXPECT_NEAR(sequence->frame(i).timestamp_s, frames[i].time, 1e-5);
    }
  }
  for (std::size_t i : {std::size_t{0}, frames.size() - 1}) {
    const auto simulated = sim.scan(0, i);
    const auto read = sequence->load_scan(i);
    ASSERT_EQ(read.size(), simulated.size()) << c.name;
    double worst = 0;
    for (std::size_t k = 0; k < read.size(); ++k) {
      const auto &a = read.points[k], &b = simulated.points[k];
      worst = std::max({worst, std::abs(double(a.x) - b.x), std::abs(double(a.y) - b.y),
                        std::abs(double(a.z) - b.z)});
      ASSERT_NEAR(a.intensity, b.intensity,
                  c.format == DatasetFormat::kNclt ? 0.5 / 255 + 1e-6 : 1e-6);
      if (read.has_ring()) {
        ASSERT_EQ(read.ring[k], simulated.ring[k]);
      }
      if (read.has_time()) {
        ASSERT_FLOAT_EQ(read.time[k], simulated.time[k]);
      }
    }
    EXPECT_LE(worst, c.point_tolerance) << c.name;
    if (c.format == DatasetFormat::kNclt || c.format == DatasetFormat::kHelipr) {
      EXPECT_TRUE(read.has_ring());
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Formats, RoundTrip,
    ::testing::Values(FormatCase{"kitti", DatasetFormat::kKitti, data::DatasetFormat::kKitti,
                                 "hdl64e", "00", 0},
                      FormatCase{"nclt", DatasetFormat::kNclt, data::DatasetFormat::kNclt, "hdl32e",
                                 "2012-01-15", 0.0025 + 1e-5},
                      FormatCase{"helipr", DatasetFormat::kHelipr, data::DatasetFormat::kHelipr,
                                 "vlp16", "Roundabout01", 0},
                      FormatCase{"generic", DatasetFormat::kGeneric, data::DatasetFormat::kGeneric,
                                 "xt32", "warehouse01", 0}),
    [](const auto& test_case) { return std::string(test_case.param.name); });

TEST(DatasetWriter, NcltFilesUseTheUpsideDownAxes) {
  testing::TempDir dir;
  data::Scan scan;
  scan.points = {{10.0f, 2.0f, -1.5f, 0.5f}};
  scan.ring = {7};
  write_nclt_scan(dir / "a.bin", scan);
  const auto raw = data::read_nclt_scan(dir / "a.bin", data::NcltAxes::kRaw);
  ASSERT_EQ(raw.size(), 1u);
  EXPECT_NEAR(raw.points[0].x, 10.0, 0.003);
  EXPECT_NEAR(raw.points[0].y, -2.0, 0.003);
  EXPECT_NEAR(raw.points[0].z, 1.5 - 1.03, 0.003);  // z toward the ground, origin 1.03 m off
  EXPECT_EQ(raw.ring[0], 7);
  EXPECT_EQ(fs::file_size(dir / "a.bin"), 8u);
  scan.points[0].x = 300;  // beyond the +-100 / +227 m encoding
  EXPECT_THROW(write_nclt_scan(dir / "b.bin", scan), Error);
  scan.ring.clear();
  EXPECT_THROW(write_nclt_scan(dir / "c.bin", scan), Error);
}

TEST(DatasetWriter, KittiScanIsTheRawRecordArray) {
  testing::TempDir dir;
  data::Scan scan;
  scan.points = {{1, 2, 3, 0.25f}, {-4, 5, -6, 1}};
  write_kitti_scan(dir / "000000.bin", scan);
  EXPECT_EQ(fs::file_size(dir / "000000.bin"), 32u);
  const auto read = data::read_kitti_scan(dir / "000000.bin");
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read.points[1].z, -6.0f);
  EXPECT_EQ(read.points[0].intensity, 0.25f);
}

}  // namespace
}  // namespace lidarpr::sim
