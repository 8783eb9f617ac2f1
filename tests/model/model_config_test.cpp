// The `model` config section: defaults, overrides and validation messages.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "config/experiment.h"
#include "core/error.h"
#include "support/error_matchers.h"

namespace {

using lidarpr::config::load_experiment;
using ::testing::HasSubstr;

std::string error_of(const std::vector<std::string>& overrides) {
  return lidarpr::testing::message_of([&] { load_experiment(std::nullopt, overrides); });
}

TEST(ModelConfig, DefaultsAndOverrides) {
  const auto defaults = load_experiment(std::nullopt, {}).config.model;
  EXPECT_EQ(defaults.device, "auto");
  EXPECT_EQ(defaults.lora.rank, 16);
  EXPECT_EQ(defaults.lora.targets, "attn.(qkv|proj)|mlp.(fc1|fc2)");
  EXPECT_EQ(defaults.head.type, lidarpr::model::HeadType::kNetVlad);
  EXPECT_EQ(defaults.head.netvlad.clusters, 64);
  EXPECT_EQ(defaults.precision, lidarpr::model::Precision::kFloat32);
  EXPECT_EQ(defaults.threads, 0);
  const auto loaded =
      load_experiment(std::nullopt,
                      {"model.head.type=mean_std", "model.device=cuda:1",
                       "model.lora.targets=attn\\.(qkv|proj)$", "model.input_channels=1",
                       "model.precision=int8", "model.threads=1"})
          .config.model;
  EXPECT_EQ(loaded.precision, lidarpr::model::Precision::kInt8);
  EXPECT_EQ(loaded.threads, 1);
  EXPECT_EQ(loaded.head.type, lidarpr::model::HeadType::kMeanStd);
  EXPECT_EQ(loaded.device, "cuda:1");
  EXPECT_EQ(loaded.lora.targets, "attn\\.(qkv|proj)$");
  EXPECT_EQ(loaded.input_channels, 1);
}

TEST(ModelConfig, BadValuesAreReportedWithTheKey) {
  EXPECT_THAT(error_of({"model.device=gpu"}),
              HasSubstr("model.device: got 'gpu', expected auto, cpu, cuda or cuda:N"));
  EXPECT_THAT(error_of({"model.device=cuda:x"}), HasSubstr("model.device: got 'cuda:x'"));
  EXPECT_THAT(error_of({"model.lora.targets=(qkv"}),
              HasSubstr("model.lora.targets: got '(qkv', expected a non-empty valid ECMAScript "
                        "regular expression"));
  EXPECT_THAT(error_of({"model.lora.dropout=1"}),
              HasSubstr("model.lora.dropout: got '1', expected in [0, 1)"));
  EXPECT_THAT(error_of({"model.lora.rank=0"}), HasSubstr("model.lora.rank: got '0'"));
  EXPECT_THAT(error_of({"model.head.type=vlad"}),
              HasSubstr("model.head.type: got 'vlad', expected one of netvlad"));
  EXPECT_THAT(error_of({"model.head.netvlad.clusters=0"}),
              HasSubstr("model.head.netvlad.clusters: got '0'"));
  EXPECT_THAT(error_of({"model.input_channels=0"}), HasSubstr("model.input_channels: got '0'"));
  EXPECT_THAT(error_of({"model.precision=fp16"}),
              HasSubstr("model.precision: got 'fp16', expected one of fp32, bf16, int8"));
  EXPECT_THAT(error_of({"model.threads=-1"}), HasSubstr("model.threads: got '-1'"));
}

}  // namespace
