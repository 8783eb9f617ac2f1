#include "config/experiment.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "config/loader.h"
#include "config/schema.h"
#include "core/error.h"
#include "support/error_matchers.h"
#include "support/test_support.h"

namespace lidarpr::config {
namespace {

using ::testing::HasSubstr;

TEST(Experiment, DefaultsNeedNoFile) {
  const auto loaded = load_experiment(std::nullopt, {});
  EXPECT_EQ(loaded.config.seed, 1024u);
  EXPECT_EQ(loaded.config.experiment, "default");
  EXPECT_EQ(loaded.config.output.root, "outputs");
  EXPECT_EQ(loaded.origin, "defaults");
}

TEST(Experiment, RenderedConfigLoadsBackToTheSameConfig) {
  testing::TempDir dir;
  const auto file = dir.write("e.yaml", "experiment: polar\nseed: 7\noutput: {log_level: debug}\n");
  const auto loaded = load_experiment(file, {"output.root=/tmp/runs"});
  const std::string rendered = render_experiment(loaded.config);
  const auto again = load_experiment(dir.write("again.yaml", rendered), {});
  EXPECT_EQ(again.config.experiment, "polar");
  EXPECT_EQ(again.config.seed, 7u);
  EXPECT_EQ(again.config.output.root, "/tmp/runs");
  EXPECT_EQ(again.config.output.log_level, LogLevel::kDebug);
  EXPECT_EQ(render_experiment(again.config), rendered);
}

TEST(Experiment, RenderKeysShowsOnlyTheNamedKeys) {
  ExperimentConfig config;
  config.seed = 7;
  config.eval.normalize = false;
  EXPECT_EQ(render_keys(config, {"seed", "eval.normalize"}), "seed: 7\neval.normalize: false\n");
  const std::string train = render_keys(config, {"train"});
  EXPECT_THAT(train, HasSubstr("epochs: 50"));
  EXPECT_THAT(train, ::testing::Not(HasSubstr("normalize")));
  config.eval.recall_at = {1};
  EXPECT_EQ(render_keys(config, {"train"}), train);  // other sections do not show
  EXPECT_THROW(render_keys(config, {"train.no_such_key"}), std::logic_error);
}

TEST(Experiment, ErrorsNameFileKeyValueAndExpectation) {
  testing::TempDir dir;
  const auto file = dir.write("e.yaml", "output:\n  log_level: loud\n");
  try {
    load_experiment(file, {});
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(),
                HasSubstr("e.yaml:2:14: output.log_level: got 'loud', expected one of "
                          "trace, debug, info, warn, error"));
  }
  try {
    load_experiment(std::nullopt, {"experiment=a/b"});
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(),
                HasSubstr("experiment: got 'a/b', expected a plain name without '/'"));
  }
  // Voxel grids reach 2^20 voxels each way: a voxel too small for a scan is refused by key.
  EXPECT_THAT(
      [&] { load_experiment(std::nullopt, {"loop.policy.verification.voxel_size_m=1e-6"}); },
      testing::ThrowsError(::testing::AllOf(
          HasSubstr("loop.policy.verification.voxel_size_m: got "),
          HasSubstr("expected 0 (every point) or >= 0.001 (the grid holds 2^21 voxels"))));
  EXPECT_THAT([&] { load_experiment(std::nullopt, {"preprocess.voxel_size=0.0005"}); },
              testing::ThrowsError(::testing::AllOf(HasSubstr("preprocess.voxel_size: got "),
                                                    HasSubstr("expected 0 (off) or >= 0.001"))));
  EXPECT_NO_THROW(load_experiment(std::nullopt, {"preprocess.voxel_size=0.001"}));
  // Coarse-to-fine levels: coarsest first.
  EXPECT_THAT(
      [&] { load_experiment(std::nullopt, {"loop.policy.verification.coarse_voxels_m=[1, 2]"}); },
      testing::ThrowsError(
          ::testing::AllOf(HasSubstr("loop.policy.verification.coarse_voxels_m: got "),
                           HasSubstr("sizes in [0.001, 100] m, decreasing"))));
  EXPECT_EQ(load_experiment(std::nullopt, {"loop.policy.verification.coarse_voxels_m=[4, 2, 1]"})
                .config.loop.policy.verification.coarse_voxels_m,
            (std::vector<double>{4.0, 2.0, 1.0}));
}

TEST(Experiment, SettingsOfAnotherHeadOrLossAreRefusedByName) {
  const auto message = [](const std::vector<std::string>& overrides) {
    try {
      load_experiment(std::nullopt, overrides);
    } catch (const Error& error) {
      return std::string(error.what());
    }
    return std::string("(no error)");
  };
  EXPECT_THAT(message({"model.head.type=mixvpr", "model.head.salad.clusters=32"}),
              HasSubstr("model.head.salad: is set, but it applies only with model.head.type "
                        "salad"));
  EXPECT_THAT(message({"model.head.boq.queries=8"}),
              HasSubstr("model.head.boq: is set, but it applies only with model.head.type boq"));
  EXPECT_THAT(message({"train.loss.type=multi_similarity", "train.loss.margin=0.2"}),
              HasSubstr("train.loss.margin: is set, but it applies only with train.loss.type "
                        "triplet"));
  EXPECT_THAT(message({"train.loss.multi_similarity.beta=40"}),
              HasSubstr("applies only with train.loss.type multi_similarity"));
  EXPECT_THAT(message({"train.place_batch.places=8"}),
              HasSubstr("train.place_batch: is set, but it applies only with train.loss.type "
                        "multi_similarity"));
  EXPECT_THAT(message({"train.loss.type=multi_similarity", "train.micro_batch_tuples=2"}),
              HasSubstr("mines pairs across the whole batch"));
  // The right keys with the right type, and defaults written out, load.
  EXPECT_EQ(message({"model.head.type=salad", "model.head.salad.clusters=32",
                     "model.head.mixvpr.depth=4", "train.loss.type=multi_similarity",
                     "train.place_batch.places=8", "train.loss.margin=0.1"}),
            "(no error)");
}

TEST(Experiment, TheModelDescribesImagesOfItsTrainingProjectionsSize) {
  const auto range =
      load_experiment(std::nullopt, {"train.data.projection=range", "projection.range.height=32"})
          .config;
  EXPECT_EQ(range.model.image_height, 32);
  EXPECT_EQ(range.model.image_width, 512);
  const auto bev = load_experiment(std::nullopt, {}).config;
  EXPECT_EQ(bev.model.image_height, 256);
  EXPECT_EQ(bev.model.image_width, 256);
}

TEST(Experiment, EveryKeyIsDocumented) {
  const auto keys = experiment_keys();
  ASSERT_FALSE(keys.empty());
  for (const auto& key : keys) {
    EXPECT_FALSE(key.description.empty()) << key.key;
    EXPECT_FALSE(key.type.empty()) << key.key;
  }
}

}  // namespace
}  // namespace lidarpr::config
