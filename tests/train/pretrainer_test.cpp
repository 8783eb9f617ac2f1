#include "train/pretrainer.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "core/error.h"
#include "model/backbone.h"
#include "model/place_model.h"
#include "support/error_matchers.h"
#include "support/test_support.h"
#include "synthetic.h"
#include "tiny_model.h"
#include "train/info_nce.h"

namespace lidarpr::train {
namespace {

using lidarpr::testing::TempDir;
using ::testing::HasSubstr;

// The symmetric InfoNCE written out from its definition, in double precision, one row
// and one column at a time: -log( exp(s_ii / T) / sum over the j not left out of
// exp(s_ij / T) ), averaged over rows, and the same over columns, the two halved.
double reference_info_nce(const std::vector<std::vector<double>>& s,
                          const std::vector<std::vector<bool>>& left_out, double t) {
  const std::size_t n = s.size();
  double rows = 0.0, columns = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    double row_sum = 0.0, column_sum = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      if (j != i && left_out[i][j]) continue;
      row_sum += std::exp(s[i][j] / t);
    }
    for (std::size_t j = 0; j < n; ++j) {
      // Column i holds s_ji: positive i against anchor j, left out when (j, i) is.
      if (j != i && left_out[j][i]) continue;
      column_sum += std::exp(s[j][i] / t);
    }
    rows += -std::log(std::exp(s[i][i] / t) / row_sum);
    columns += -std::log(std::exp(s[i][i] / t) / column_sum);
  }
  return 0.5 * (rows / static_cast<double>(n) + columns / static_cast<double>(n));
}

TEST(InfoNce, MatchesTheDefinitionWithEntriesLeftOut) {
  torch::manual_seed(5);
  const std::int64_t n = 5;
  const auto a = torch::nn::functional::normalize(
      torch::randn({n, 8}), torch::nn::functional::NormalizeFuncOptions().dim(1));
  const auto p = torch::nn::functional::normalize(
      torch::randn({n, 8}), torch::nn::functional::NormalizeFuncOptions().dim(1));
  auto ambiguous = torch::zeros({n, n}, torch::kBool);
  std::vector<std::vector<bool>> left_out(n, std::vector<bool>(n, false));
  for (const auto& [i, j] : std::vector<std::pair<int, int>>{{0, 1}, {3, 2}, {4, 0}, {2, 2}}) {
    ambiguous[i][j] = true;
    left_out[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = true;
  }
  const auto s = torch::matmul(a, p.t());
  std::vector<std::vector<double>> similarity(n, std::vector<double>(n));
  for (std::int64_t i = 0; i < n; ++i) {
    for (std::int64_t j = 0; j < n; ++j) {
      similarity[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = s[i][j].item<double>();
    }
  }
  for (const double t : {0.1, 0.5}) {
    const auto result = info_nce(a, p, ambiguous, t);
    EXPECT_NEAR(result.loss.item<double>(), reference_info_nce(similarity, left_out, t), 1e-4)
        << "temperature " << t;
  }
  // Accuracy: the positive is the most similar candidate of every anchor when the pairs
  // are the same vectors.
  EXPECT_DOUBLE_EQ(info_nce(a, a, torch::zeros({n, n}, torch::kBool), 0.1).accuracy, 1.0);
}

constexpr ImageShape kWide{3, 32, 64};
constexpr ImageShape kSquare{3, 32, 32};

/// Two sessions of one world (the same blobs) around one loop, the second 3 m further out
/// and with heavy per-frame noise of its own, joined: positives pair the sessions.
struct World {
  data::FrameSet frames;
  testing::BlobSource images;
  World(std::uint64_t world_seed, ImageShape shape)
      : frames(two_sessions()), images(frames, shape, world_seed, 0.3, 16.0, world_seed + 100) {}
  static data::FrameSet two_sessions() {
    auto set = testing::loop_frames(1, 36, 25.0, 7);
    const auto outer = testing::loop_frames(1, 36, 28.0, 8);
    for (std::size_t i = 0; i < 36; ++i) {
      set.positions.push_back(outer.positions[i]);
      set.frame_ids.push_back(1000 + outer.frame_ids[i]);
      set.times.push_back(100.0 + outer.times[i]);
    }
    return set;
  }
};

PretrainerSettings tiny_settings(const std::filesystem::path& backbone, int steps) {
  PretrainerSettings settings;
  settings.seed = 17;
  settings.output.progress = ProgressMode::kOff;
  settings.model.backbone = backbone.string();
  settings.model.device = lidarpr::testing::test_device();
  settings.model.head.type = model::HeadType::kMeanStd;
  settings.pretrain.steps = steps;
  settings.pretrain.batch_pairs = 12;
  settings.pretrain.lr = 2e-3;
  settings.pretrain.schedule.warmup_steps = 4;
  return settings;
}

std::vector<PretrainPool> pools_of(const std::vector<World*>& worlds) {
  std::vector<PretrainPool> pools;
  for (std::size_t w = 0; w < worlds.size(); ++w) {
    PretrainPool pool;
    pool.name = "world" + std::to_string(w);
    pool.frames = worlds[w]->frames;
    pool.images = &worlds[w]->images;
    pool.tuples = testing::tuples_excluding(3);
    pools.push_back(pool);
  }
  return pools;
}

/// Recall@1 of the second session's frames against the first's: the nearest descriptor
/// is within 5 m.
double cross_session_recall(Pretrainer& pretrainer, std::size_t pool, const World& world) {
  std::vector<std::size_t> all(world.frames.positions.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  const auto d = pretrainer.describe(pool, all);
  const auto dim = static_cast<std::size_t>(pretrainer.descriptor_dim());
  std::size_t correct = 0;
  for (std::size_t q = 36; q < 72; ++q) {
    double best = 1e30;
    std::size_t match = 0;
    for (std::size_t r = 0; r < 36; ++r) {
      double distance = 0.0;
      for (std::size_t k = 0; k < dim; ++k) {
        const double diff = d[q * dim + k] - d[r * dim + k];
        distance += diff * diff;
      }
      if (distance < best) best = distance, match = r;
    }
    if ((world.frames.positions[q] - world.frames.positions[match]).norm() < 5.0) ++correct;
  }
  return static_cast<double>(correct) / 36.0;
}

TEST(Pretrainer, LearnsPlacesInEveryPoolAndIsDeterministic) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone);
  World wide(5, kWide), square(9, kSquare);
  const auto pools = pools_of({&wide, &square});
  Pretrainer pretrainer(tiny_settings(backbone, 80), pools);
  EXPECT_EQ(pretrainer.descriptor_dim(), 128);           // mean+std of 64 channels
  EXPECT_GT(pretrainer.trainable_parameters(), 100000);  // the backbone's weights
  const double wide_before = cross_session_recall(pretrainer, 0, wide);
  const double square_before = cross_session_recall(pretrainer, 1, square);
  const std::atomic<bool> stop{false};
  const auto summary = pretrainer.run(stop);
  ASSERT_EQ(summary.steps.size(), 80u);
  EXPECT_EQ(summary.steps[0].pool, 0u);
  EXPECT_EQ(summary.steps[1].pool, 1u);  // the pools take turns
  double first = 0.0, last = 0.0;
  for (std::size_t k = 0; k < 10; ++k) {
    first += summary.steps[k].loss;
    last += summary.steps[70 + k].loss;
  }
  EXPECT_LT(last, 0.4 * first) << first / 10 << " -> " << last / 10;
  const double wide_after = cross_session_recall(pretrainer, 0, wide);
  const double square_after = cross_session_recall(pretrainer, 1, square);
  EXPECT_GT(wide_after, wide_before + 0.5) << wide_before << " -> " << wide_after;
  EXPECT_GT(square_after, square_before + 0.5) << square_before << " -> " << square_after;

  // The same seed, the same steps: the same losses, bit for bit.
  Pretrainer again(tiny_settings(backbone, 6), pools);
  const auto repeat = again.run(stop);
  for (std::size_t k = 0; k < 6; ++k) EXPECT_EQ(repeat.steps[k].loss, summary.steps[k].loss) << k;
}

// pretrain.augment_rotation turns the images of a pool that can turn (here by column
// rolls, as range and polar images), with draws fixed by the seed; a pool that cannot turn
// (the front view's) is read as stored either way.
TEST(Pretrainer, RotationAugmentationTurnsOnlyPoolsThatCanTurn) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone);
  World world(5, kWide);
  const std::atomic<bool> stop{false};
  const auto losses = [&](TensorYaw yaw, bool augment) {
    auto pools = pools_of({&world});
    pools[0].yaw = yaw;
    auto settings = tiny_settings(backbone, 3);
    settings.pretrain.augment_rotation = augment;
    Pretrainer pretrainer(settings, pools);
    std::vector<double> out;
    for (const auto& step : pretrainer.run(stop).steps) out.push_back(step.loss);
    return out;
  };
  const auto rolled = losses(TensorYaw::kColumnRoll, true);
  EXPECT_NE(rolled, losses(TensorYaw::kColumnRoll, false));
  EXPECT_EQ(rolled, losses(TensorYaw::kColumnRoll, true));
  EXPECT_EQ(losses(TensorYaw::kNone, true), losses(TensorYaw::kNone, false));
}

TEST(Pretrainer, WritesABackboneThatLoadsWithItsProvenance) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone);
  TempDir dir;
  World world(5, kWide);
  Pretrainer pretrainer(tiny_settings(backbone, 6), pools_of({&world}));
  const std::atomic<bool> stop{false};
  pretrainer.run(stop);
  const auto file = dir.path() / "sub" / "pretrained.pt";
  pretrainer.save_backbone(
      file, {{"pretrain_identity", "0123456789abcdef"}, {"pretrain_data", "world0: blobs"}});
  const model::Backbone loaded(file, c10::Device(c10::kCPU));
  const model::Backbone start(backbone, c10::Device(c10::kCPU));
  EXPECT_EQ(loaded.info().arch, start.info().arch);
  EXPECT_EQ(loaded.info().embed_dim, start.info().embed_dim);
  EXPECT_EQ(loaded.info().parameter_count, start.info().parameter_count);
  EXPECT_EQ(loaded.info().provenance.at("pretrain_identity"), "0123456789abcdef");
  EXPECT_EQ(loaded.info().provenance.at("pretrain_data"), "world0: blobs");
  EXPECT_TRUE(start.info().provenance.empty());

  // A place model on the written file describes as the pretrainer does; on the start
  // file it does not (the weights changed).
  model::ModelConfig config;
  config.backbone = file.string();
  config.device = lidarpr::testing::test_device();
  config.head.type = model::HeadType::kMeanStd;
  model::PlaceModel on_file(config, 1);
  config.backbone = backbone.string();
  model::PlaceModel on_start(config, 1);
  const std::vector<std::size_t> frames = {0, 10, 40};
  const auto expected = pretrainer.describe(0, frames);
  auto images = torch::empty({3, kWide.channels, kWide.height, kWide.width});
  for (std::size_t i = 0; i < frames.size(); ++i) {
    world.images.read(frames[i], 0.0, images[static_cast<std::int64_t>(i)].data_ptr<float>());
  }
  const auto got = on_file.describe(images).contiguous();
  const auto before = on_start.describe(images).contiguous();
  float worst = 0.0f, moved = 0.0f;
  for (std::int64_t k = 0; k < got.numel(); ++k) {
    worst =
        std::max(worst, std::abs(got.data_ptr<float>()[k] - expected[static_cast<std::size_t>(k)]));
    moved = std::max(moved,
                     std::abs(before.data_ptr<float>()[k] - expected[static_cast<std::size_t>(k)]));
  }
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT(moved, 1e-3);

  // Provenance replaces an attribute of the same name when the file is pretrained again.
  Pretrainer second(tiny_settings(file, 2), pools_of({&world}));
  second.run(stop);
  second.save_backbone(file, {{"pretrain_identity", "fedcba9876543210"}});
  const model::Backbone reloaded(file, c10::Device(c10::kCPU));
  EXPECT_EQ(reloaded.info().provenance.at("pretrain_identity"), "fedcba9876543210");
  EXPECT_EQ(reloaded.info().provenance.at("pretrain_data"), "world0: blobs");
}

TEST(Pretrainer, ADivergingStepStopsWithTheStepNamed) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone);
  World world(5, kWide);
  auto settings = tiny_settings(backbone, 20);
  settings.pretrain.lr = 1e30;
  settings.pretrain.schedule.warmup_steps = 0;
  Pretrainer pretrainer(settings, pools_of({&world}));
  std::int64_t completed = 0;
  const std::atomic<bool> stop{false};
  const std::string message = lidarpr::testing::message_of(
      [&] { pretrainer.run(stop, [&](const PretrainStep& step) { completed = step.step; }); });
  EXPECT_THAT(message, HasSubstr(fmt::format("pretraining diverged at step {} (pool world0): the ",
                                             completed + 1)));
  EXPECT_LT(completed, 20);
}

TEST(Pretrainer, BadSettingsAreNamed) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone);
  World world(5, kWide);
  auto netvlad = tiny_settings(backbone, 2);
  netvlad.model.head.type = model::HeadType::kNetVlad;
  EXPECT_THAT([&] { Pretrainer(netvlad, pools_of({&world})); },
              lidarpr::testing::ThrowsError(HasSubstr("cannot use model.head.type 'netvlad'")));
  EXPECT_THAT([&] { Pretrainer(tiny_settings(backbone, 2), {}); },
              lidarpr::testing::ThrowsError(HasSubstr("no (world, projection) pool")));
  auto far_apart = pools_of({&world});
  far_apart[0].tuples.positive_distance_m = 0.01;  // no frame has a positive
  far_apart[0].tuples.negative_distance_m = 0.02;
  EXPECT_THAT([&] { Pretrainer(tiny_settings(backbone, 2), far_apart); },
              lidarpr::testing::ThrowsError(HasSubstr("pretrain pool world0")));
  auto one_channel = tiny_settings(backbone, 2);
  one_channel.model.input_channels = 1;
  EXPECT_THAT(
      [&] { Pretrainer(one_channel, pools_of({&world})); },
      lidarpr::testing::ThrowsError(HasSubstr("have 3 channels but model.input_channels is 1")));
}

}  // namespace
}  // namespace lidarpr::train
