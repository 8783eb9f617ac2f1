#include "config/presets.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "config/experiment.h"
#include "core/error.h"
#include "support/test_support.h"

namespace lidarpr::config {
namespace {

using ::testing::HasSubstr;

TEST(Presets, EachProtocolSetsItsPublishedKeys) {
  struct Expected {
    const char* preset;
    eval::Regime regime;
    double positive, negative;
  };
  for (const Expected& e : {Expected{"paper", eval::Regime::kIntra, 5.0, 0.0},
                            Expected{"bevplace", eval::Regime::kIntra, 5.0, 0.0},
                            Expected{"scancontext", eval::Regime::kTimeWindow, 4.0, 0.0},
                            Expected{"logg3d", eval::Regime::kTimeWindow, 3.0, 20.0},
                            Expected{"logg3d_mulran", eval::Regime::kTimeWindow, 3.0, 20.0},
                            Expected{"overlaptransformer", eval::Regime::kTimeWindow, 4.0, 0.0}}) {
    SCOPED_TRACE(e.preset);
    const auto config =
        load_experiment(std::nullopt, {std::string("eval.preset=") + e.preset}).config.eval;
    EXPECT_EQ(config.preset, e.preset);
    EXPECT_EQ(config.regime, e.regime);
    EXPECT_EQ(config.positive_distance, e.positive);
    EXPECT_EQ(config.negative_distance, e.negative);
  }
  const auto bevplace = load_experiment(std::nullopt, {"eval.preset=bevplace"}).config.eval;
  EXPECT_EQ(bevplace.intra.split.at("06"), 600);
  EXPECT_EQ(bevplace.intra.split.at("02"), 3400);
  EXPECT_EQ(bevplace.intra.gap_frames, 200);
  const auto paper = load_experiment(std::nullopt, {"eval.preset=paper"}).config.eval;
  EXPECT_EQ(paper.intra.split.at("06"), 1000);
  EXPECT_EQ(paper.intra.gap_frames, 0);
  const auto logg3d = load_experiment(std::nullopt, {"eval.preset=logg3d"}).config.eval;
  EXPECT_EQ(logg3d.time_window.gap_s, 30.0);
  EXPECT_EQ(
      load_experiment(std::nullopt, {"eval.preset=logg3d_mulran"}).config.eval.time_window.gap_s,
      90.0);
  const auto scancontext = load_experiment(std::nullopt, {"eval.preset=scancontext"}).config.eval;
  EXPECT_EQ(scancontext.time_window.gap_s, 0.0);
  EXPECT_EQ(scancontext.time_window.gap_frames, 49);
  const auto overlap =
      load_experiment(std::nullopt, {"eval.preset=overlaptransformer"}).config.eval;
  EXPECT_EQ(overlap.time_window.gap_frames, 100);
  EXPECT_EQ(overlap.time_window.first_query, 150);
}

TEST(Presets, KeysWrittenInTheConfigWinOverThePreset) {
  testing::TempDir dir;
  const auto file = dir.write(
      "sc5.yaml",
      "eval:\n  preset: scancontext\n  positive_distance: 5\n  time_window: {gap_frames: 60}\n");
  const auto config = load_experiment(file, {}).config.eval;
  EXPECT_EQ(config.positive_distance, 5.0);      // Scan Context's later 5 m evaluator
  EXPECT_EQ(config.time_window.gap_frames, 60);  // the config's key
  EXPECT_EQ(config.time_window.gap_s, 0.0);      // the preset's key beside it
  EXPECT_EQ(config.regime, eval::Regime::kTimeWindow);
  // An override wins as well, and a split entry merges into the preset's split.
  const auto split =
      load_experiment(std::nullopt, {"eval.preset=bevplace", "eval.intra.split={\"00\": 2000}"})
          .config.eval.intra.split;
  EXPECT_EQ(split.at("00"), 2000);
  EXPECT_EQ(split.at("06"), 600);
}

TEST(Presets, RenderedConfigKeepsThePresetAndLoadsBackTheSame) {
  testing::TempDir dir;
  const auto loaded = load_experiment(std::nullopt, {"eval.preset=logg3d"});
  const std::string rendered = render_experiment(loaded.config);
  EXPECT_THAT(rendered, HasSubstr("preset: \"logg3d\""));
  const auto again = load_experiment(dir.write("again.yaml", rendered), {});
  EXPECT_EQ(render_experiment(again.config), rendered);
}

TEST(Presets, UnknownPresetAndBadNeutralZoneAreConfigErrors) {
  try {
    load_experiment(std::nullopt, {"eval.preset=kitti_best"});
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("eval.preset: got 'kitti_best', expected one of"));
    EXPECT_THAT(error.what(), HasSubstr("logg3d"));
  }
  try {
    load_experiment(std::nullopt, {"eval.negative_distance=4"});  // tau is 5 m
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("greater than positive_distance"));
  }
}

TEST(Presets, EveryPresetNamesItsSource) {
  for (const auto& preset : eval_presets()) {
    SCOPED_TRACE(preset.name);
    EXPECT_FALSE(preset.description.empty());
    EXPECT_EQ(preset.yaml.rfind("# ", 0), 0u) << "the preset's YAML opens with its source";
    EXPECT_EQ(find_eval_preset(preset.name), &preset);
  }
  EXPECT_EQ(find_eval_preset("none"), nullptr);
}

}  // namespace
}  // namespace lidarpr::config
