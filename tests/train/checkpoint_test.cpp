#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>

#include "core/atomic_file.h"
#include "core/error.h"
#include "support/test_support.h"
#include "train/checkpoint_store.h"
#include "train/triplet_loss.h"

namespace lidarpr::train {
namespace {

using lidarpr::testing::TempDir;
using ::testing::HasSubstr;

TrainerState sample_state(std::int64_t step) {
  TrainerState state;
  state.epoch = 3;
  state.step_in_epoch = 7;
  state.global_step = step;
  state.order_rng_state = {1, 2, 0xFFFFFFFFFFFFFFFFull, 4, 0, 0};
  state.config_hash = "0123456789abcdef";
  state.best_recall = 0.625;
  state.best_epoch = 2;
  state.mining_epoch = 2;
  state.mining_violating = 17;
  state.negatives = 2;
  return state;
}

MiningState sample_mining() {
  MiningState mining;
  mining.epoch = 2;
  mining.violating = 17;
  mining.tuples = {{0, 5, {9, 12}}, {3, 4, {20, 21}}};
  return mining;
}

TEST(CheckpointStore, StateRoundTripsAndLinksMoveAtomically) {
  TempDir dir;
  CheckpointStore store(dir.path());
  EXPECT_FALSE(store.link("last"));
  const auto write_tensors = [](const std::filesystem::path& d) {
    atomic_write_file(d / "model.pt", "m");
  };
  const auto first = store.write(sample_state(10), sample_mining(), true, write_tensors);
  EXPECT_EQ(first.filename(), "ckpt-000000010");
  const auto second = store.write(sample_state(20), sample_mining(), false, write_tensors);
  EXPECT_EQ(store.link("last")->filename(), "ckpt-000000020");
  EXPECT_EQ(store.link("best")->filename(), "ckpt-000000010");
  // The same step again gets a fresh folder; the replaced one (unreferenced) is removed.
  const auto again = store.write(sample_state(20), MiningState{}, false, write_tensors);
  EXPECT_EQ(again.filename(), "ckpt-000000020-2");
  EXPECT_FALSE(std::filesystem::exists(second));
  const TrainerState state = CheckpointStore::read_state(again, nullptr);
  EXPECT_EQ(state.order_rng_state, sample_state(20).order_rng_state);
  EXPECT_EQ(state.epoch, 3);
  EXPECT_EQ(state.step_in_epoch, 7u);
  EXPECT_EQ(state.global_step, 20);
  EXPECT_EQ(state.config_hash, "0123456789abcdef");
  EXPECT_DOUBLE_EQ(state.best_recall, 0.625);
  const auto third = store.write(sample_state(30), MiningState{}, true, write_tensors);
  EXPECT_FALSE(std::filesystem::exists(first));  // neither link names them any more
  EXPECT_FALSE(std::filesystem::exists(again));
  EXPECT_EQ(store.link("best")->filename(), third.filename());
  EXPECT_EQ(store.link("last")->filename(), third.filename());
  EXPECT_EQ(std::filesystem::read_symlink(store.folder() / "last"), "ckpt-000000030");
}

// A write that fails half-way (a full disk) leaves neither a hidden temporary folder nor a
// moved link: the previous checkpoint stays `last`.
TEST(CheckpointStore, AFailedWriteLeavesNothingBehind) {
  TempDir dir;
  CheckpointStore store(dir.path());
  const auto first =
      store.write(sample_state(5), sample_mining(), false,
                  [](const std::filesystem::path& d) { atomic_write_file(d / "model.pt", "m"); });
  EXPECT_THROW(store.write(sample_state(6), sample_mining(), false,
                           [](const std::filesystem::path& d) {
                             atomic_write_file(d / "model.pt", "half");
                             fail("No space left on device");
                           }),
               Error);
  std::vector<std::string> entries;
  for (const auto& entry : std::filesystem::directory_iterator(store.folder())) {
    entries.push_back(entry.path().filename().string());
  }
  std::sort(entries.begin(), entries.end());
  EXPECT_EQ(entries, (std::vector<std::string>{first.filename().string(), "last"}));
  EXPECT_EQ(*store.link("last"), first);
}

TEST(CheckpointStore, MiningStateRoundTripsAndBadFilesAreNamed) {
  TempDir dir;
  CheckpointStore store(dir.path());
  const auto folder =
      store.write(sample_state(5), sample_mining(), false,
                  [](const std::filesystem::path& d) { atomic_write_file(d / "model.pt", "m"); });
  MiningState mining;
  CheckpointStore::read_state(folder, &mining);
  ASSERT_EQ(mining.tuples.size(), 2u);
  EXPECT_EQ(mining.epoch, 2);
  EXPECT_EQ(mining.tuples[1].anchor, 3u);
  EXPECT_EQ(mining.tuples[1].positive, 4u);
  EXPECT_EQ(mining.tuples[1].negatives, (std::vector<std::size_t>{20, 21}));

  std::filesystem::remove(folder / "mining.npy");
  try {
    CheckpointStore::read_state(folder, &mining);
    FAIL();
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("mined at epoch 2 but has no mining.npy"));
  }
  atomic_write_file(folder / "state.json", R"({"format": "lidarpr-trainer-state", "epoch": "x"})");
  try {
    CheckpointStore::read_state(folder, nullptr);
    FAIL();
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("state.json: key 'epoch' has the wrong type"));
  }
  atomic_write_file(folder / "state.json", "{}");
  try {
    CheckpointStore::read_state(folder, nullptr);
    FAIL();
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("not a lidarpr trainer state"));
  }
  std::filesystem::remove(folder / "state.json");
  try {
    CheckpointStore::read_state(folder, nullptr);
    FAIL();
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("has no state.json"));
  }
}

TEST(TripletLoss, MatchesAHandComputation) {
  // One tuple in 2-D: a = (1, 0), p = (0.8, 0.6), n1 = (0, 1), n2 = (1, 0.1) (normalised inside).
  auto d = torch::tensor({1.0f, 0.0f, 0.8f, 0.6f, 0.0f, 1.0f, 10.0f, 1.0f}).view({1, 4, 2});
  const double dp = std::sqrt(0.2 * 0.2 + 0.6 * 0.6);
  const double dn1 = std::sqrt(2.0);
  const Eigen::Vector2d n2 = Eigen::Vector2d(10, 1).normalized();
  const double dn2 = (Eigen::Vector2d(1, 0) - n2).norm();
  LossConfig config;
  config.margin = 0.5;
  const double expected = std::max(0.0, dp - dn1 + 0.5) + std::max(0.0, dp - dn2 + 0.5);
  EXPECT_NEAR(triplet_loss(d, config).item<double>(), expected, 1e-6);
  config.reduction = LossReduction::kMean;
  EXPECT_NEAR(triplet_loss(d, config).item<double>(), expected / 2, 1e-6);
  // Identical anchor and positive: a finite gradient.
  auto same =
      torch::tensor({1.0f, 0.0f, 1.0f, 0.0f, 0.0f, 1.0f}).view({1, 3, 2}).requires_grad_(true);
  triplet_loss(same, config).sum().backward();
  EXPECT_TRUE(torch::isfinite(same.grad()).all().item<bool>());
  try {
    triplet_loss(torch::zeros({2, 2, 4}), config);
    FAIL();
  } catch (const Error& error) {
    EXPECT_THAT(error.what(),
                HasSubstr("expects descriptors [T, 2 + K, D] with K >= 1, got 2, 2, 4"));
  }
}

}  // namespace
}  // namespace lidarpr::train
