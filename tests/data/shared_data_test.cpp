// Tests on the real samples in ../shared/data (skipped when ../shared is absent).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "data/ground_truth.h"
#include "data/open_sequence.h"
#include "data/scan_readers.h"
#include "support/kitti_loop_pairs.h"
#include "support/test_support.h"

namespace lidarpr::data {
namespace {

TEST(SharedKitti, RealScansPosesAndLoopPairs) {
  LIDARPR_REQUIRE_SHARED(shared);
  DatasetConfig config;
  config.format = DatasetFormat::kKitti;
  config.root = (shared / "data/kitti").string();
  const auto seq = open_sequence(config, "00");
  ASSERT_EQ(seq->size(), 34u);
  EXPECT_EQ(seq->frame(33).frame_id, 4524);
  EXPECT_NEAR(seq->frame(1).timestamp_s, 0.1037359, 1e-7);
  // Frame 0's cam0 pose is the identity, so its Velodyne pose is too.
  EXPECT_LT(
      (seq->frame(0).T_world_sensor.matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(),
      1e-6);
  // The Velodyne frame is z up: the car drives in the x-y plane.
  double max_height = 0;
  for (const auto& frame : seq->frames())
    max_height = std::max(max_height, std::abs(frame.T_world_sensor.translation().z()));
  EXPECT_LT(max_height, 30.0);

  const Scan scan = seq->load_scan(0);
  EXPECT_GT(scan.size(), 115000u);
  EXPECT_LT(scan.size(), 130000u);
  EXPECT_EQ(std::filesystem::file_size(seq->frame(0).scan_path), 1994688u);
  EXPECT_EQ(scan.size(), 1994688u / 16);  // no NaN in KITTI

  // Converted official poses put every listed loop pair within a few metres, and the
  // ground truth finds each pair (tau 5 m, 2-D, excluding 300 frames).
  std::map<std::int64_t, std::size_t> index_of;
  for (std::size_t k = 0; k < seq->size(); ++k) index_of[seq->frame(k).frame_id] = k;
  const auto pairs = lidarpr::testing::read_kitti_loop_pair_list(shared);
  ASSERT_EQ(pairs.size(), 17u);
  RevisitCriteria criteria;
  criteria.planar = true;
  criteria.exclude_frames = 300;
  const FrameSet frames = frame_set_of(*seq);
  const auto positives = find_positives(frames, frames, criteria, true);
  for (const auto& pair : pairs) {
    const auto a = index_of.at(std::stoll(pair.candidate_frame));
    const auto b = index_of.at(std::stoll(pair.query_frame));
    const double d =
        (seq->frame(a).T_world_sensor.translation() - seq->frame(b).T_world_sensor.translation())
            .head<2>()
            .norm();
    EXPECT_LT(d, 5.0) << pair.candidate_frame << " " << pair.query_frame;
    EXPECT_NEAR(d, pair.distance_m, 1.0) << pair.candidate_frame << " " << pair.query_frame;
    EXPECT_THAT(positives[a], ::testing::Contains(b))
        << pair.candidate_frame << " " << pair.query_frame;
  }
}

const std::vector<double> kHdl32e = {-30.67, -9.33, -29.33, -8.00, -28.00, -6.67, -26.67, -5.33,
                                     -25.33, -4.00, -24.00, -2.67, -22.67, -1.33, -21.33, 0.00,
                                     -20.00, 1.33,  -18.67, 2.67,  -17.33, 4.00,  -16.00, 5.33,
                                     -14.67, 6.67,  -13.33, 8.00,  -12.00, 9.33,  -10.67, 10.67};

/// Median elevation [deg] per laser id, over points beyond 5 m.
std::vector<double> median_elevations(const Scan& scan) {
  std::vector<std::vector<double>> per_ring(32);
  for (std::size_t k = 0; k < scan.size(); ++k) {
    const auto& p = scan.points[k];
    const double rho = std::hypot(p.x, p.y);
    if (rho > 5.0)
      per_ring.at(scan.ring[k]).push_back(std::atan2(p.z, rho) * 180.0 / 3.14159265358979323846);
  }
  std::vector<double> medians;
  for (auto& values : per_ring) {
    std::nth_element(values.begin(),
                     values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2), values.end());
    medians.push_back(values.empty() ? NAN : values[values.size() / 2]);
  }
  return medians;
}

TEST(SharedNclt, ElevationsMatchTheHdl32eTableUnderTheUprightConvention) {
  LIDARPR_REQUIRE_SHARED(shared);
  DatasetConfig config;
  config.format = DatasetFormat::kNclt;
  config.root = (shared / "data/nclt").string();
  config.nclt_axes = NcltAxes::kUpright;
  const auto seq = open_sequence(config, "2012-01-15");
  ASSERT_EQ(seq->size(), 1u);
  EXPECT_FALSE(seq->has_poses());  // no ground-truth csv in ../shared
  EXPECT_NEAR(seq->frame(0).timestamp_s, 1326652795.280148, 1e-6);
  const Scan upright = seq->load_scan(0);
  ASSERT_EQ(upright.size(), 188368u / 8);
  const auto medians = median_elevations(upright);
  for (int laser = 0; laser < 32; ++laser) {
    // Upside down: beam l's elevation is minus the table's, about the optical centre.
    EXPECT_NEAR(medians[static_cast<std::size_t>(laser)], -kHdl32e[static_cast<std::size_t>(laser)],
                0.1)
        << laser;
    EXPECT_NEAR(seq->sensor().elevations_deg[static_cast<std::size_t>(laser)],
                -kHdl32e[static_cast<std::size_t>(laser)], 1e-12);
  }
  // The paper convention (x, -y, -z) keeps z up but not the optical centre: elevations are
  // off by degrees for the low beams; raw keeps +z toward the ground.
  const auto path = seq->frame(0).scan_path;
  const Scan paper = read_nclt_scan(path, NcltAxes::kPaper);
  const Scan raw = read_nclt_scan(path, NcltAxes::kRaw);
  double paper_error = 0;
  const auto paper_medians = median_elevations(paper);
  for (std::size_t l = 0; l < 32; ++l)
    paper_error = std::max(paper_error, std::abs(paper_medians[l] + kHdl32e[l]));
  EXPECT_GT(paper_error, 1.0);
  for (std::size_t k = 0; k < paper.size(); k += 97) {
    EXPECT_FLOAT_EQ(paper.points[k].y, -raw.points[k].y);
    EXPECT_FLOAT_EQ(paper.points[k].z, -raw.points[k].z);
    EXPECT_NEAR(upright.points[k].z, paper.points[k].z - kNcltOpticalCentreOffset, 1e-5);
  }
  // Upright, the ground lies a few metres below and buildings rise far above; read raw,
  // the "ground" would be 18 m under the sensor.
  float low = 0, high = 0, raw_low = 0;
  for (const auto& p : upright.points) low = std::min(low, p.z), high = std::max(high, p.z);
  for (const auto& p : raw.points) raw_low = std::min(raw_low, p.z);
  EXPECT_GT(low, -5.0f);
  EXPECT_GT(high, 10.0f);
  EXPECT_LT(raw_low, -15.0f);
}

}  // namespace
}  // namespace lidarpr::data
