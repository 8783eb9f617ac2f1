// The place model over the projection cache: banks of a tiny simulated sequence, their
// export, and evaluation from the model against evaluation from the exported bank.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bank/bank.h"
#include "config/experiment.h"
#include "core/atomic_file.h"
#include "core/build_features.h"
#include "core/checksum.h"
#include "core/error.h"
#include "data/open_sequence.h"
#include "describe/describe_fixture.h"
#include "describe/model_evaluation.h"
#include "describe/sequence_describer.h"
#include "eval/report.h"
#include "model/model_fixture.h"
#include "model/place_model.h"
#include "support/test_support.h"

namespace lidarpr::describe {
namespace {

namespace fs = std::filesystem;
using lidarpr::testing::TempDir;
using ::testing::HasSubstr;

/// What describe reads of a test's experiment config.
DescribeSettings settings_of(const ExperimentConfig& config) {
  return config::describe_settings(config);
}

/// metrics.json without its wall time.
nlohmann::json metrics_without_time(const fs::path& dir) {
  auto json = nlohmann::json::parse(read_file(dir / "metrics.json"));
  json.erase("seconds");
  return json;
}

TEST(SequenceDescriber, BankHoldsUnitNormDescriptorsOfEveryFrame) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const auto config = testing::tiny_experiment(backbone, work.path());
  SequenceDescriber describer(settings_of(config), {});
  const auto bank = describer.describe("00", Purpose::kEvaluation);
  const auto sequence = data::open_sequence(config.dataset, "00");

  ASSERT_EQ(bank.size(), sequence->size());
  ASSERT_GE(bank.size(), 25u);
  // NetVLAD: K * C values, K = 4 clusters of the tiny backbone's channels.
  model::PlaceModel reference(config.model, config.seed);
  EXPECT_EQ(bank.descriptors.dim, static_cast<std::size_t>(reference.descriptor_dim()));
  EXPECT_EQ(bank.descriptors.dim % 4, 0u);
  for (std::size_t i = 0; i < bank.size(); ++i) {
    double norm = 0;
    for (std::size_t j = 0; j < bank.descriptors.dim; ++j)
      norm += std::pow(bank.descriptors.row(i)[j], 2);
    EXPECT_NEAR(std::sqrt(norm), 1.0, 1e-5) << "row " << i;
    EXPECT_EQ(bank.frame_ids[i], sequence->frame(i).frame_id);
    EXPECT_EQ(bank.timestamps[i], sequence->frame(i).timestamp_s);
    EXPECT_TRUE(bank.poses[i].matrix() == sequence->frame(i).T_world_sensor.matrix());
  }
  // Not all frames look alike: the descriptors depend on the scans.
  double spread = 0;
  for (std::size_t j = 0; j < bank.descriptors.dim; ++j) {
    spread += std::abs(bank.descriptors.row(0)[j] - bank.descriptors.row(bank.size() / 2)[j]);
  }
  EXPECT_GT(spread, 1e-3);

  EXPECT_EQ(bank.meta.describer, "dinov3-netvlad-bev-untrained-kmeans-00");
  EXPECT_EQ(bank.meta.checkpoint_checksum, "");
  EXPECT_EQ(bank.meta.projection_hash,
            projection_hash(settings_of(config), projection::ProjectionKind::kBev));
  EXPECT_EQ(bank.meta.projection_hash.size(), 16u);
  EXPECT_EQ(bank.meta.dataset, "kitti");
  EXPECT_EQ(bank.meta.sequence, "00");
  EXPECT_TRUE(bank.meta.normalized);
  // Only the requested projection's cache was built.
  std::size_t files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(work / "cache")) {
    if (entry.path().extension() == ".lpc") {
      ++files;
      EXPECT_EQ(entry.path().filename().string().rfind("bev-", 0), 0u) << entry.path();
    }
  }
  EXPECT_EQ(files, 1u);
}

TEST(SequenceDescriber, UntrainedModelIsReproducibleFromTheSeed) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  auto config = testing::tiny_experiment(backbone, work.path());
  const auto first =
      SequenceDescriber(settings_of(config), {}).describe("00", Purpose::kEvaluation);
  const auto again =
      SequenceDescriber(settings_of(config), {}).describe("00", Purpose::kEvaluation);
  EXPECT_EQ(first.descriptors.values, again.descriptors.values);
  // The k-means sequence chosen up front: "01" described by the model initialised on "00".
  SequenceDescriber initialised_on_00(settings_of(config), {"", "", "00"});
  const auto other_session = initialised_on_00.describe("01", Purpose::kEvaluation);
  EXPECT_EQ(other_session.meta.describer, "dinov3-netvlad-bev-untrained-kmeans-00");
  SequenceDescriber initialised_on_01(settings_of(config), {});
  EXPECT_NE(initialised_on_01.describe("01", Purpose::kEvaluation).descriptors.values,
            other_session.descriptors.values);
  EXPECT_EQ(initialised_on_01.describer_name(), "dinov3-netvlad-bev-untrained-kmeans-01");
  config.seed = 8;
  const auto other =
      SequenceDescriber(settings_of(config), {}).describe("00", Purpose::kEvaluation);
  EXPECT_NE(first.descriptors.values, other.descriptors.values);
}

TEST(SequenceDescriber, AReducedPrecisionIsNamedAndDescribesCloseToFloat32) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  auto config = testing::tiny_experiment(backbone, work.path());
  const auto fp32 = SequenceDescriber(settings_of(config), {}).describe("00", Purpose::kEvaluation);
  config.model.precision = model::Precision::kInt8;
  const auto int8 = SequenceDescriber(settings_of(config), {}).describe("00", Purpose::kEvaluation);
  EXPECT_EQ(int8.meta.describer, "dinov3-netvlad-bev-untrained-kmeans-00-int8");
  ASSERT_EQ(int8.descriptors.values.size(), fp32.descriptors.values.size());
  EXPECT_NE(int8.descriptors.values, fp32.descriptors.values);
  // Row by row (L2-normalised): the int8 descriptor points where the float32 one does.
  const std::size_t d = int8.descriptors.dim;
  ASSERT_TRUE(int8.meta.normalized);
  for (std::size_t row = 0; row < int8.descriptors.rows; ++row) {
    double dot = 0.0;
    for (std::size_t j = 0; j < d; ++j)
      dot += static_cast<double>(int8.descriptors.values[row * d + j]) *
             fp32.descriptors.values[row * d + j];
    EXPECT_GT(dot, 0.99) << "frame " << row;
  }
}

TEST(SequenceDescriber, OtherProjectionAndPolarShape) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const auto config = testing::tiny_experiment(backbone, work.path());
  SequenceDescriber describer(settings_of(config), {"", "polar", ""});
  EXPECT_EQ(describer.projection(), projection::ProjectionKind::kPolar);
  const auto bank = describer.describe("00", Purpose::kExport);
  EXPECT_EQ(bank.meta.describer, "dinov3-netvlad-polar-untrained-kmeans-00");
  EXPECT_NE(bank.meta.projection_hash,
            projection_hash(settings_of(config), projection::ProjectionKind::kBev));
  EXPECT_GT(bank.size(), 0u);

  try {
    SequenceDescriber bad(settings_of(config), {"", "sideways", ""});
    FAIL() << "an unknown projection was accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("sideways"));
  }
}

TEST(SequenceDescriber, ExportedBankRoundTripsAndNumpyReadsIt) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const auto config = testing::tiny_experiment(backbone, work.path());
  SequenceDescriber describer(settings_of(config), {});
  const auto bank = describer.describe("00", Purpose::kExport);
  const auto dir = work / "bank";
  bank::write_bank(dir, bank);
  for (const char* name : {"descriptors.npy", "poses.npy", "timestamps.npy", "frame_ids.npy",
                           "meta.json", "index.faiss"}) {
    EXPECT_TRUE(fs::is_regular_file(dir / name)) << name;
  }
  const auto read = bank::read_bank(dir);
  EXPECT_EQ(read.descriptors.values, bank.descriptors.values);
  EXPECT_EQ(read.descriptors.dim, bank.descriptors.dim);
  EXPECT_EQ(read.frame_ids, bank.frame_ids);
  EXPECT_EQ(read.timestamps, bank.timestamps);
  EXPECT_EQ(read.meta.describer, bank.meta.describer);
  EXPECT_EQ(read.meta.projection_hash, bank.meta.projection_hash);
  EXPECT_EQ(read.meta.sequence, "00");
  for (std::size_t i = 0; i < bank.size(); ++i)
    EXPECT_TRUE(read.poses[i].matrix() == bank.poses[i].matrix());

  if (!lidarpr::testing::python_has("numpy"))
    LIDARPR_SKIP() << "no numpy: the Python check is skipped";
  const auto script = work.write("check.py", fmt::format(R"(import json, numpy as np, sys
d = sys.argv[1]
x = np.load(d + "/descriptors.npy"); p = np.load(d + "/poses.npy")
t = np.load(d + "/timestamps.npy"); f = np.load(d + "/frame_ids.npy")
m = json.load(open(d + "/meta.json"))
assert x.dtype == np.float32 and x.shape == ({}, {}), x.shape
assert p.dtype == np.float64 and p.shape == ({}, 4, 4), p.shape
assert t.shape == ({},) and f.shape == ({},)
assert np.allclose(np.linalg.norm(x, axis=1), 1, atol=1e-5)
assert np.allclose(p[:, 3], [0, 0, 0, 1])
print("ok", f[0], f[-1])
)",
                                                         bank.size(), bank.descriptors.dim,
                                                         bank.size(), bank.size(), bank.size()));
  const auto result = lidarpr::testing::run_command(fmt::format(
      "'{}' '{}' '{}'", lidarpr::testing::python_binary(), script.string(), dir.string()));
  EXPECT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output,
              HasSubstr(fmt::format("ok {} {}", bank.frame_ids.front(), bank.frame_ids.back())));
}

TEST(ModelEvaluation, EqualsEvaluationOfTheExportedBank) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const auto config = testing::tiny_experiment(backbone, work.path());
  SequenceDescriber describer(settings_of(config), {});
  ModelEvaluationOptions options;
  options.bank_root = work / "banks";
  const auto evaluations = evaluate_model(describer, settings_of(config), options, work / "model");
  ASSERT_EQ(evaluations.size(), 1u);
  EXPECT_EQ(evaluations[0].folder, work / "model");
  const auto& metrics = evaluations[0].result.metrics;
  EXPECT_GT(evaluations[0].result.outcomes.size(), 0u);

  auto bank = bank::read_bank(work / "banks" / "00");
  const auto result = eval::evaluate(bank, nullptr, config.eval);
  eval::write_evaluation(work / "bank", result, bank, bank, config.eval);
  EXPECT_EQ(metrics_without_time(work / "model"), metrics_without_time(work / "bank"));
  EXPECT_EQ(read_file(work / "model" / "matches.csv"), read_file(work / "bank" / "matches.csv"));
  EXPECT_EQ(read_file(work / "model" / "pr_curve.csv"), read_file(work / "bank" / "pr_curve.csv"));
  EXPECT_EQ(fs::is_regular_file(work / "model" / "pr_curve.png"), build::kWithOpenCv);
  EXPECT_EQ(fs::is_regular_file(work / "model" / "trajectory.png"), build::kWithOpenCv);
  // The second lap revisits the first: queries with positives exist.
  const auto json = metrics_without_time(work / "model");
  EXPECT_EQ(json.at("descriptor_dimension").get<std::size_t>(), bank.descriptors.dim);
  EXPECT_EQ(json.at("describer").get<std::string>(), "dinov3-netvlad-bev-untrained-kmeans-00");
  EXPECT_GT(metrics.queries_with_positive, 0u);
}

TEST(ModelEvaluation, ReusesAMatchingBankAndRecomputesAStaleOne) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  auto config = testing::tiny_experiment(backbone, work.path());
  ModelEvaluationOptions options;
  options.bank_root = work / "banks";
  const auto meta = work / "banks" / "00" / "meta.json";
  const DescribeOptions init_on_00{"", "", "00"};  // the describer's name is known up front
  {
    SequenceDescriber describer(settings_of(config), init_on_00);
    bank_of(describer, "00", Purpose::kEvaluation, options.bank_root);
  }
  const auto written = fs::last_write_time(meta);
  const std::string before = read_file(work / "banks" / "00" / "descriptors.npy");
  {
    SequenceDescriber describer(settings_of(config), init_on_00);
    const auto bank = bank_of(describer, "00", Purpose::kEvaluation, options.bank_root);
    EXPECT_EQ(fs::last_write_time(meta), written);
    EXPECT_GT(bank.size(), 0u);
  }
  config.preprocess.max_range = 30.0;  // another projection hash
  SequenceDescriber describer(settings_of(config), init_on_00);
  const auto bank = bank_of(describer, "00", Purpose::kEvaluation, options.bank_root);
  EXPECT_EQ(bank::read_bank(work / "banks" / "00").meta.projection_hash,
            projection_hash(settings_of(config), describer.projection()));
  EXPECT_EQ(bank.meta.projection_hash,
            projection_hash(settings_of(config), describer.projection()));
  EXPECT_NE(read_file(work / "banks" / "00" / "descriptors.npy"), before);
}

TEST(ModelEvaluation, UntrainedBankOfOtherModelSettingsIsNotReused) {
  // No checkpoint tells these models apart: the bank's model_hash must.
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  auto config = testing::tiny_experiment(backbone, work.path());
  const fs::path root = work / "banks";
  const DescribeOptions init_on_00{"", "", "00"};
  std::string first_hash;
  {
    SequenceDescriber describer(settings_of(config), init_on_00);
    first_hash = bank_of(describer, "00", Purpose::kEvaluation, root).meta.model_hash;
  }
  EXPECT_EQ(first_hash.size(), 16u);
  const std::string before = read_file(root / "00" / "descriptors.npy");
  config.model.head.netvlad.clusters += 2;  // another D, the same describer name
  SequenceDescriber describer(settings_of(config), init_on_00);
  const auto bank = bank_of(describer, "00", Purpose::kEvaluation, root);
  EXPECT_NE(bank.meta.model_hash, first_hash);
  EXPECT_EQ(bank::read_bank(root / "00").meta.model_hash, bank.meta.model_hash);
  EXPECT_NE(read_file(root / "00" / "descriptors.npy"), before);
  // Another seed changes the k-means and LoRA draws: not reused either.
  config.seed += 1;
  SequenceDescriber reseeded(settings_of(config), init_on_00);
  EXPECT_NE(bank_of(reseeded, "00", Purpose::kEvaluation, root).meta.model_hash,
            bank.meta.model_hash);
}
TEST(ModelEvaluation, InterRegimeSearchesTheDatabaseSession) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  auto config = testing::tiny_experiment(backbone, work.path());
  config.dataset.sequences = {"00", "01"};
  config.eval.regime = eval::Regime::kInter;
  SequenceDescriber describer(settings_of(config), {});
  const auto evaluations = evaluate_model(describer, settings_of(config), {}, work / "out");
  ASSERT_EQ(evaluations.size(), 1u);
  EXPECT_EQ(evaluations[0].result.sequence, "01");
  EXPECT_EQ(evaluations[0].result.database_sequence, "00");
  // Database first: the untrained NetVLAD took its clusters from the database session.
  EXPECT_EQ(evaluations[0].result.describer, "dinov3-netvlad-bev-untrained-kmeans-00");
  EXPECT_GT(evaluations[0].result.metrics.queries_with_positive, 0u);
  EXPECT_TRUE(fs::is_regular_file(work / "out" / "metrics.json"));

  // Several intra evaluations go to one folder per sequence.
  config.eval.regime = eval::Regime::kMap;
  const auto maps = evaluate_model(describer, settings_of(config), {}, work / "maps");
  ASSERT_EQ(maps.size(), 2u);
  EXPECT_TRUE(fs::is_regular_file(work / "maps" / "00" / "metrics.json"));
  EXPECT_TRUE(fs::is_regular_file(work / "maps" / "01" / "metrics.json"));
}

TEST(ModelEvaluation, TargetsOfEachRegime) {
  const auto intra = evaluation_targets(eval::Regime::kIntra, {"00", "02"}, "");
  ASSERT_EQ(intra.size(), 2u);
  EXPECT_EQ(intra[1].queries, "02");
  EXPECT_EQ(intra[1].database, "02");
  const auto inter = evaluation_targets(eval::Regime::kInter, {"a", "b", "c"}, "b");
  ASSERT_EQ(inter.size(), 2u);
  EXPECT_EQ(inter[0].queries, "a");
  EXPECT_EQ(inter[0].database, "b");
  EXPECT_EQ(inter[1].queries, "c");
  try {
    evaluation_targets(eval::Regime::kInter, {"a"}, "");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("at least one query session"));
  }
  try {
    evaluation_targets(eval::Regime::kInter, {"a", "b"}, "z");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("--database-sequence z: not among the evaluated sequences (a, b)"));
  }
  try {
    evaluation_targets(eval::Regime::kMap, {}, "");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("dataset.sequences is empty"));
  }
}

TEST(SequenceDescriber, LoadsACheckpointAndRecordsItsChecksum) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  auto config = testing::tiny_experiment(backbone, work.path());
  config.model.head.type = model::HeadType::kGem;  // saved without a k-means initialisation
  const auto checkpoint = work / "best";
  model::PlaceModel(config.model, config.seed).save_checkpoint(checkpoint);
  SequenceDescriber describer(settings_of(config), {checkpoint, "", ""});
  const auto bank = describer.describe("00", Purpose::kEvaluation);
  EXPECT_EQ(bank.meta.checkpoint_checksum, hex64(checksum_file(checkpoint)));
  EXPECT_EQ(bank.meta.describer, "dinov3-gem-bev");
  // LoRA B = 0 in the saved model: the same descriptors as the untrained model's.
  const auto untrained =
      SequenceDescriber(settings_of(config), {}).describe("00", Purpose::kEvaluation);
  ASSERT_EQ(untrained.descriptors.values.size(), bank.descriptors.values.size());
  for (std::size_t i = 0; i < bank.descriptors.values.size(); ++i) {
    ASSERT_NEAR(untrained.descriptors.values[i], bank.descriptors.values[i], 1e-5);
  }
}

TEST(SequenceDescriber, MissingCheckpointIsAClearError) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const auto config = testing::tiny_experiment(backbone, work.path());
  try {
    SequenceDescriber describer(settings_of(config), {work / "nowhere" / "best", "", ""});
    FAIL() << "a missing checkpoint was accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("checkpoint " + (work / "nowhere" / "best").string() + ": no such file"));
  }
}

TEST(SequenceDescriber, CheckpointOfAnotherBackboneIsAClearError) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  LIDARPR_REQUIRE_TINY_BACKBONE(other, 2);
  TempDir work;
  auto config = testing::tiny_experiment(backbone, work.path());
  config.model.head.type = model::HeadType::kGem;
  const auto checkpoint = work / "best";
  model::PlaceModel(config.model, config.seed).save_checkpoint(checkpoint);
  config.model.backbone = other.string();
  try {
    SequenceDescriber describer(settings_of(config), {checkpoint, "", ""});
    FAIL() << "a checkpoint of another backbone was accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("was trained on backbone"));
    EXPECT_THAT(e.what(), HasSubstr(checkpoint.string()));
  }
}

TEST(SequenceDescriber, ChannelMismatchNamesTheCacheAndTheKey) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  auto config = testing::tiny_experiment(backbone, work.path());
  config.projection.bev.channels = {"z", "intensity"};  // NetVLAD: checked before its k-means
  SequenceDescriber describer(settings_of(config), {});
  try {
    describer.describe("00", Purpose::kEvaluation);
    FAIL() << "2 channels were fed to a 3-channel model";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("the cached projection has 2 channels but model.input_channels is 3"));
    EXPECT_THAT(e.what(), HasSubstr(".lpc"));
  }
}

TEST(SequenceDescriber, SequenceWithoutPosesIsExportedButNotEvaluated) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  // KITTI 11-21 style: scans and times, no poses file.
  const auto root = work / "kitti";
  fs::create_directories(root / "sequences");
  fs::copy(testing::tiny_dataset() / "sequences" / "00", root / "sequences" / "11",
           fs::copy_options::recursive);
  auto config = testing::tiny_experiment(backbone, work.path());
  config.dataset.root = root.string();
  config.dataset.sequences = {"11"};
  SequenceDescriber describer(settings_of(config), {});
  const auto bank = describer.describe("11", Purpose::kExport);
  EXPECT_GT(bank.size(), 0u);
  EXPECT_TRUE(bank.poses.back().matrix().isIdentity());
  try {
    evaluate_model(describer, settings_of(config), {}, work / "out");
    FAIL() << "a sequence without poses was evaluated";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("evaluation"));
    EXPECT_THAT(e.what(), HasSubstr("11"));
  }
  EXPECT_FALSE(fs::exists(work / "out" / "metrics.json"));
}

}  // namespace
}  // namespace lidarpr::describe
