// The `simulation` section binds from YAML with the engine's strict checks, and its
// defaults (a generated trajectory: no ../shared needed) simulate.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "config/experiment.h"
#include "core/error.h"
#include "sim/simulator.h"
#include "support/test_support.h"

namespace lidarpr::sim {
namespace {

using ::testing::HasSubstr;

TEST(SimConfig, YamlBindsEveryKnob) {
  testing::TempDir dir;
  const auto file = dir.write("sim.yaml", R"(seed: 7
simulation:
  world: warehouse
  format: nclt
  sensor: hdl32e
  root: out/nclt
  trajectory: {shape: figure_eight, length: 300, laps: 3, spacing: time, frame_interval: 0.2}
  noise: {range_noise: 0.01, dropout: 0.0}
  sessions:
    - {name: "2012-01-15"}
    - {name: "2012-02-04", reverse: true, lateral_offset: 3.5, change: 0.4, vegetation: false, dynamic_density: 2}
)");
  const auto loaded = config::load_experiment(file, {});
  const auto& s = loaded.config.simulation;
  EXPECT_EQ(loaded.config.seed, 7u);
  EXPECT_EQ(s.world, WorldPreset::kWarehouse);
  EXPECT_EQ(s.format, DatasetFormat::kNclt);
  EXPECT_EQ(s.trajectory.shape, TrajectoryShape::kFigureEight);
  EXPECT_EQ(s.trajectory.spacing, FrameSpacing::kTime);
  EXPECT_EQ(s.trajectory.laps, 3);
  ASSERT_EQ(s.sessions.size(), 2u);
  EXPECT_TRUE(s.sessions[1].reverse);
  EXPECT_FALSE(s.sessions[1].vegetation);
  EXPECT_DOUBLE_EQ(s.sessions[1].change, 0.4);
  EXPECT_DOUBLE_EQ(s.noise.dropout, 0.0);
}

TEST(SimConfig, ResolvedConfigReadsBackTheSame) {
  testing::TempDir dir;
  ExperimentConfig config;
  config.simulation.sessions.push_back(
      SessionConfig{"02", true, -2.0, 0.7, false, true, false, 3.0});
  const auto file = dir.write("resolved.yaml", config::render_experiment(config));
  const auto again = config::load_experiment(file, {}).config.simulation;
  ASSERT_EQ(again.sessions.size(), 3u);
  EXPECT_EQ(again.sessions[2].name, "02");
  EXPECT_TRUE(again.sessions[2].reverse);
  EXPECT_FALSE(again.sessions[2].parked);
  EXPECT_DOUBLE_EQ(again.sessions[2].lateral_offset, -2.0);
  EXPECT_DOUBLE_EQ(again.sessions[1].lateral_offset, 3.5);
  EXPECT_EQ(again.sensor, "hdl64e");
}

TEST(SimConfig, BadValuesNameKeyAndExpectation) {
  testing::TempDir dir;
  auto message = [&](const std::string& yaml) -> std::string {
    const auto file = dir.write("bad.yaml", yaml);
    try {
      config::load_experiment(file, {});
    } catch (const Error& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_THAT(message("simulation: {world: forest}\n"), HasSubstr("simulation.world"));
  EXPECT_THAT(message("simulation: {world: forest}\n"), HasSubstr("outdoor, warehouse"));
  EXPECT_THAT(message("simulation: {sessions: [{name: a}, {name: a}]}\n"),
              HasSubstr("distinct session names"));
  EXPECT_THAT(message("simulation: {sessions: [{name: a, change: 2}]}\n"),
              HasSubstr("simulation.sessions"));
  EXPECT_THAT(message("simulation: {trajectory: {source: file}}\n"),
              HasSubstr("a poses file when source is 'file'"));
  EXPECT_THAT(message("simulation: {trajectory: {lenght: 3}}\n"), HasSubstr("lenght"));
}

TEST(SimConfig, DefaultsSimulateWithoutSharedData) {
  SimulationConfig config;  // generated loop, HDL-64E, two sessions
  config.trajectory.max_frames = 2;
  config.sensor = "vlp16";  // keep the test fast; the geometry is the default one
  const Simulation sim(config, ExperimentConfig{}.seed);
  ASSERT_EQ(sim.sessions().size(), 2u);
  EXPECT_EQ(sim.sessions()[0].frames.size(), 2u);
  EXPECT_GT(sim.scan(1, 1).size(), 15000u);
}

}  // namespace
}  // namespace lidarpr::sim
