// LoRA by weight re-parameterisation on the TorchScript backbone.
#include "model/lora.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/error.h"
#include "model/backbone.h"
#include "model/model_fixture.h"
#include "model/place_model.h"

namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using namespace lidarpr::model;

at::Tensor images(std::int64_t batch, std::int64_t h, std::int64_t w, std::uint64_t seed = 7) {
  torch::manual_seed(seed);
  return torch::rand({batch, 3, h, w});
}

ModelConfig mean_std_config(const std::filesystem::path& path) {
  auto config = lidarpr::model::testing::tiny_config(path);
  config.head.type = HeadType::kMeanStd;
  return config;
}

TEST(Lora, TargetsTheLinearLayersAndCountsTheirParameters) {
  LIDARPR_REQUIRE_TINY_BACKBONE(path, 1);
  PlaceModel model(mean_std_config(path), 1024);
  ASSERT_NE(model.lora(), nullptr);
  const auto names = model.lora()->target_names();
  // The default targets are the blocks' linears: patch_embed.proj is left alone.
  EXPECT_THAT(names, ElementsAre("blocks.0.attn.qkv", "blocks.0.attn.proj", "blocks.0.mlp.fc1",
                                 "blocks.0.mlp.fc2", "blocks.1.attn.qkv", "blocks.1.attn.proj",
                                 "blocks.1.mlp.fc1", "blocks.1.mlp.fc2"));
  // r * (in + out): qkv 64+192, proj 64+64, fc1 64+256, fc2 256+64 = 1024 per block, r = 4.
  const auto counts = model.parameter_counts();
  EXPECT_EQ(counts.lora, 2 * 4 * 1024);
  EXPECT_EQ(counts.lora_adapted, 2 * (64 * 192 + 64 * 64 + 64 * 256 + 256 * 64));
  EXPECT_EQ(counts.head, 0);
  EXPECT_EQ(counts.trainable(), counts.lora);
  EXPECT_EQ(model.lora_parameters().size(), 16u);
  for (const auto& p : model.lora_parameters()) EXPECT_TRUE(p.requires_grad());
}

TEST(Lora, QkvOnlyRegexAndNoMatchError) {
  LIDARPR_REQUIRE_TINY_BACKBONE(path, 1);
  auto config = mean_std_config(path);
  config.lora.targets = "attn\\.qkv$";
  PlaceModel model(config, 1);
  EXPECT_EQ(model.lora()->target_names().size(), 2u);
  EXPECT_EQ(model.parameter_counts().lora, 2 * 4 * (64 + 192));
  config.lora.targets = "nothing_here";
  try {
    PlaceModel broken(config, 1);
    FAIL() << "no error";
  } catch (const lidarpr::Error& error) {
    EXPECT_THAT(
        error.what(),
        HasSubstr("model.lora.targets 'nothing_here' matches no Linear or convolution layer"));
  }
}

TEST(Lora, PatchEmbeddingConvolutionIsAdaptedAsAPerPatchLinearMap) {
  LIDARPR_REQUIRE_TINY_BACKBONE(path, 1);
  auto config = mean_std_config(path);
  config.lora.targets = "patch_embed.proj";
  PlaceModel model(config, 1);
  ASSERT_THAT(model.lora()->target_names(), ElementsAre("patch_embed.proj"));
  // Conv [64, 3, 16, 16] as [64, 768]: r * (768 + 64).
  EXPECT_EQ(model.parameter_counts().lora, 4 * (3 * 16 * 16 + 64));
  const auto x = images(2, 32, 48);
  const auto before = model.describe(x);
  torch::optim::SGD optimiser(model.lora_parameters(), torch::optim::SGDOptions(0.5));
  model.train();
  optimiser.zero_grad();
  const auto descriptors = model.forward(x);
  (descriptors[0] * descriptors[1]).sum().backward();
  ASSERT_TRUE(model.lora_parameters()[1].grad().defined());
  EXPECT_GT(model.lora_parameters()[1].grad().abs().sum().item<double>(), 0.0);
  optimiser.step();
  EXPECT_GT((model.describe(x) - before).abs().max().item<double>(), 1e-5);
  // The merged kernel is W0 + (alpha / r) (B A) reshaped to the kernel's shape.
  const auto params = model.lora()->named_parameters();
  const auto expected =
      model.lora()->original_weight("patch_embed.proj") +
      2.0 * torch::matmul(params[1].second, params[0].second).view({64, 3, 16, 16});
  const auto merged = model.backbone()
                          .module()
                          .attr("patch_embed")
                          .toModule()
                          .attr("proj")
                          .toModule()
                          .attr("weight")
                          .toTensor();
  EXPECT_TRUE(torch::allclose(merged, expected, 1e-6, 1e-6));
}

TEST(Lora, ZeroInitialisedAdapterLeavesOutputsUnchanged) {
  LIDARPR_REQUIRE_TINY_BACKBONE(path, 1);
  auto config = mean_std_config(path);
  config.lora.enabled = false;
  PlaceModel plain(config, 1);
  config.lora.enabled = true;
  config.lora.dropout = 0.5;  // dropout only scales B A, which is zero
  PlaceModel adapted(config, 1);
  const auto x = images(2, 64, 96);
  const auto reference = plain.describe(x);
  EXPECT_TRUE(torch::equal(adapted.describe(x), reference));
  adapted.train();
  const auto trained_path = adapted.forward(x).detach();
  EXPECT_TRUE(torch::allclose(trained_path, reference, 1e-6, 1e-6));
}

TEST(Lora, OneOptimiserStepChangesOutputsAndLeavesW0Untouched) {
  LIDARPR_REQUIRE_TINY_BACKBONE(path, 1);
  PlaceModel model(mean_std_config(path), 1);
  const auto x = images(2, 32, 48);
  const auto before = model.describe(x);
  const auto w0 = model.lora()->original_weight("blocks.1.mlp.fc1").clone();
  const auto backbone_before = model.backbone()
                                   .module()
                                   .attr("patch_embed")
                                   .toModule()
                                   .attr("proj")
                                   .toModule()
                                   .attr("weight")
                                   .toTensor()
                                   .clone();

  torch::optim::SGD optimiser(model.lora_parameters(), torch::optim::SGDOptions(0.5));
  model.train();
  optimiser.zero_grad();
  const auto descriptors = model.forward(x);
  // Pull the two descriptors apart: a loss with a non-zero gradient for every B.
  const auto loss = (descriptors[0] * descriptors[1]).sum();
  loss.backward();
  const auto b_grad = model.lora_parameters()[1].grad();
  ASSERT_TRUE(b_grad.defined());
  EXPECT_GT(b_grad.abs().sum().item<double>(), 0.0);
  optimiser.step();

  const auto after = model.describe(x);
  EXPECT_GT((after - before).abs().max().item<double>(), 1e-5);
  EXPECT_TRUE(torch::equal(model.lora()->original_weight("blocks.1.mlp.fc1"), w0));
  const auto backbone_after = model.backbone()
                                  .module()
                                  .attr("patch_embed")
                                  .toModule()
                                  .attr("proj")
                                  .toModule()
                                  .attr("weight")
                                  .toTensor();
  EXPECT_TRUE(torch::equal(backbone_after, backbone_before));
  // After describe() the weight in the module is the merged W0 + (alpha / r) B A.
  const auto& lora = *model.lora();
  const auto params = lora.named_parameters();
  const auto a = params[4 * 1 * 2 + 2 * 2].second;  // blocks.1.mlp.fc1.lora_A
  const auto b = params[4 * 1 * 2 + 2 * 2 + 1].second;
  ASSERT_EQ(params[4 * 1 * 2 + 2 * 2].first, "blocks.1.mlp.fc1.lora_A");
  const auto merged = model.backbone()
                          .module()
                          .attr("blocks")
                          .toModule()
                          .attr("1")
                          .toModule()
                          .attr("mlp")
                          .toModule()
                          .attr("fc1")
                          .toModule()
                          .attr("weight")
                          .toTensor();
  EXPECT_TRUE(torch::allclose(merged, w0 + lora.scale() * torch::matmul(b, a), 1e-6, 1e-7));
}

TEST(Lora, MergedEqualsUnmerged) {
  LIDARPR_REQUIRE_TINY_BACKBONE(path, 1);
  PlaceModel model(mean_std_config(path), 1);
  {
    torch::NoGradGuard no_grad;
    torch::manual_seed(3);
    for (auto& p : model.lora_parameters()) p.normal_(0.0, 0.2);  // B != 0
  }
  const auto x = images(3, 32, 32);
  model.eval();
  const auto unmerged = model.forward(x).detach();  // re-parameterised weights
  EXPECT_FALSE(model.lora()->merged());
  const auto merged = model.describe(x);  // merged once
  EXPECT_TRUE(model.lora()->merged());
  EXPECT_TRUE(torch::allclose(merged, unmerged, 1e-5, 1e-6));
  // Differs from the frozen backbone alone, so the comparison above means something.
  auto config = mean_std_config(path);
  config.lora.enabled = false;
  PlaceModel plain(config, 1);
  EXPECT_GT((plain.describe(x) - merged).abs().max().item<double>(), 1e-3);
}

TEST(Lora, DropoutIsSeededAndOnlyActiveInTraining) {
  LIDARPR_REQUIRE_TINY_BACKBONE(path, 1);
  auto config = mean_std_config(path);
  config.lora.dropout = 0.5;
  const auto x = images(2, 32, 32);
  auto run = [&](std::uint64_t seed) {
    PlaceModel model(config, seed);
    {
      torch::NoGradGuard no_grad;
      torch::manual_seed(3);
      for (auto& p : model.lora_parameters()) p.normal_(0.0, 0.2);
    }
    model.train();
    auto first = model.forward(x).detach();
    auto second = model.forward(x).detach();
    model.eval();
    auto eval_a = model.forward(x).detach();
    auto eval_b = model.forward(x).detach();
    EXPECT_TRUE(torch::equal(eval_a, eval_b));
    EXPECT_GT((first - second).abs().max().item<double>(), 1e-5);  // a new mask each forward
    return first;
  };
  EXPECT_TRUE(torch::equal(run(11), run(11)));
}

}  // namespace
