#include "describe/describe_fixture.h"

#include "sim/simulator.h"
#include "support/tiny_world.h"

namespace lidarpr::describe::testing {

const std::filesystem::path& tiny_dataset() {
  static const lidarpr::testing::TempDir dir;
  static const std::filesystem::path root = [] {
    const sim::SimulationConfig config =
        lidarpr::testing::tiny_two_session_world((dir / "kitti").string());
    sim::Simulation(config, 5).write();
    return std::filesystem::path(config.root);
  }();
  return root;
}

ExperimentConfig tiny_experiment(const std::filesystem::path& backbone,
                                 const std::filesystem::path& work) {
  ExperimentConfig config;
  config.seed = 7;
  config.experiment = "describe";
  config.output.root = (work / "runs").string();
  config.output.progress = ProgressMode::kOff;
  config.dataset.format = data::DatasetFormat::kKitti;
  config.dataset.root = tiny_dataset().string();
  config.dataset.sequences = {"00"};
  config.dataset.sensor.model = "vlp16";
  config.cache.root = (work / "cache").string();
  config.cache.threads = 2;
  auto& bev = config.projection.bev;
  bev.height = 64;
  bev.width = 64;
  bev.extent = projection::Extent::kFixed;
  bev.half_extent = 40.0;
  config.projection.polar.height = 32;
  config.projection.polar.width = 128;
  config.model.backbone = backbone.string();
  config.model.device = lidarpr::testing::test_device();
  config.model.input_channels = 3;
  config.model.batch_size = 8;
  config.model.head.netvlad.clusters = 4;
  config.model.head.netvlad.kmeans_samples_per_image = 8;
  config.model.lora.rank = 4;
  config.model.lora.alpha = 8.0;
  config.model.lora.dropout = 0.0;
  config.train.data.projection = "bev";
  config.train.head_init_frames = 16;
  config.eval.regime = eval::Regime::kIntra;
  config.eval.intra.split.clear();
  config.eval.intra.split_fraction = 0.5;  // database = first lap, queries = second lap
  config.eval.batch_size = 8;
  config.eval.pr_points = 50;
  config.eval.map.exclude_seconds = 2.0;
  config.eval.time_window.gap_s = 2.0;
  return config;
}

}  // namespace lidarpr::describe::testing
