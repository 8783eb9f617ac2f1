// The simulator's outdoor world against the 34 real KITTI 00 scans of ../shared, both
// through the paper's KITTI preprocessing (ROI x, y in (-40, 40), z in (-1.5, 1.5), curvature
// from 30 neighbours): the targets of docs/benchmarks.md (section sim), so that the simulated
// scans cannot drift away from real ones unnoticed. Skips without ../shared.
#include <gtest/gtest.h>

#include <cmath>

#include "core/distribution.h"
#include "data/open_sequence.h"
#include "data/sequence.h"
#include "projection/scan_statistics.h"
#include "sim/simulator.h"
#include "support/test_support.h"

namespace lidarpr {
namespace {

using projection::DatasetStatistics;
using projection::Statistic;

projection::PreprocessConfig paper_kitti_preprocessing() {
  projection::PreprocessConfig config;  // the defaults are the paper's ROI box
  config.curvature.k = 30;
  return config;
}

DatasetStatistics measure(const data::DatasetConfig& dataset) {
  const auto sequence = data::open_sequence(dataset, "00");
  projection::StatisticsOptions options;
  options.frames = 0;  // every frame
  const projection::ScanStatistician statistician(paper_kitti_preprocessing(), sequence->sensor(),
                                                  options);
  return projection::measure_sequence(*sequence, statistician, 2);
}

double mean_of(const DatasetStatistics& s, Statistic statistic) {
  return mean_std(s.of(statistic)).mean;
}

TEST(SimulatorRealism, OutdoorWorldMatchesRealKittiScans) {
  LIDARPR_REQUIRE_SHARED(shared);
  data::DatasetConfig real;
  real.format = data::DatasetFormat::kKitti;
  real.root = (shared / "data/kitti").string();
  const DatasetStatistics kitti = measure(real);
  ASSERT_EQ(kitti.scans, 34u);

  // The quickstart's world (seed 1024, 320 m loop), one HDL-64E drive, a frame every 10 m.
  testing::TempDir dir;
  sim::SimulationConfig config;
  config.root = (dir / "kitti").string();
  config.threads = 2;
  config.trajectory.length = 320;
  config.trajectory.laps = 2;
  config.trajectory.frame_distance = 10;
  config.sessions = {sim::SessionConfig{}};
  sim::Simulation(config, 1024).write();
  data::DatasetConfig simulated;
  simulated.format = data::DatasetFormat::kKitti;
  simulated.root = config.root;
  const DatasetStatistics world = measure(simulated);
  ASSERT_EQ(world.scans, 64u);

  auto relative = [&](Statistic s) { return mean_of(world, s) / mean_of(kitti, s) - 1.0; };
  EXPECT_LT(std::abs(relative(Statistic::kRoiPoints)), 0.15);
  EXPECT_LT(std::abs(relative(Statistic::kBevOccupancy)), 0.20);
  EXPECT_LT(std::abs(relative(Statistic::kPolarOccupancy)), 0.20);
  for (const auto s : {Statistic::kRoiZ, Statistic::kRoiIntensity, Statistic::kBevZ,
                       Statistic::kBevIntensity, Statistic::kBevCurvature}) {
    EXPECT_LT(ks_statistic(world.of(s), kitti.of(s)), 0.15) << projection::statistic_key(s);
  }
}

}  // namespace
}  // namespace lidarpr
