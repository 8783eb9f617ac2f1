// scripts/export_dinov3.py: scripted-vs-eager parity and its argument checks.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <torch/script.h>
#include <torch/torch.h>

#include <cstdlib>
#include <regex>

#include "model/model_fixture.h"
#include "support/test_support.h"

namespace {

using ::testing::HasSubstr;
using namespace lidarpr::testing;

std::string export_command(const std::string& arguments) {
  return fmt::format("'{}' '{}' {}", python_binary(),
                     (source_dir() / "scripts" / "export_dinov3.py").string(), arguments);
}

TEST(ExportScript, ScriptedMatchesEagerAtTwoSizesOneNonSquare) {
  if (!python_has("torch")) LIDARPR_SKIP() << python_binary() << " has no torch";
  TempDir dir;
  const auto out = dir / "tiny.pt";
  const auto result = run_command(export_command(fmt::format(
      "--random-init --preset tiny --seed 3 --check-sizes 32x48 96x64 -o '{}'", out.string())));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr("scripted vs eager at 32x48"));
  EXPECT_THAT(result.output, HasSubstr("scripted vs eager at 96x64"));
  EXPECT_THAT(result.output, HasSubstr("bias_mask sums (q, k, v) of block 0: [64, 0, 64]"));
  std::smatch match;
  const std::regex pattern("max abs diff scripted vs eager: ([0-9.e+-]+)");
  ASSERT_TRUE(std::regex_search(result.output, match, pattern)) << result.output;
  EXPECT_LT(std::strtod(match[1].str().c_str(), nullptr), 1e-4);
  EXPECT_TRUE(std::filesystem::is_regular_file(out));
}

TEST(ExportScript, SameSeedGivesTheSameWeights) {
  LIDARPR_REQUIRE_TINY_BACKBONE(cached, 1);
  TempDir dir;
  const auto again = dir / "again.pt";
  const auto result = run_command(
      export_command(fmt::format("--random-init --preset tiny --seed 1 -o '{}'", again.string())));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  // Files of other names differ in their archive's folder name; the weights may not.
  auto a = torch::jit::load(cached.string());
  auto b = torch::jit::load(again.string());
  const auto pa = a.named_parameters();
  const auto pb = b.named_parameters();
  ASSERT_EQ(pa.size(), pb.size());
  for (auto ia = pa.begin(), ib = pb.begin(); ia != pa.end(); ++ia, ++ib) {
    EXPECT_EQ((*ia).name, (*ib).name);
    EXPECT_TRUE(torch::equal((*ia).value, (*ib).value)) << (*ia).name;
  }
  // A file of the same name is the same bytes (the script fixes Python's string hashing,
  // which would otherwise reorder the TorchScript constants per process): checksums of a
  // backbone identify its weights.
  const auto first = dir / "a" / "same.pt";
  const auto second = dir / "b" / "same.pt";
  for (const auto& path : {first, second}) {
    std::filesystem::create_directories(path.parent_path());
    const auto made = run_command(
        export_command(fmt::format("--random-init --preset tiny --seed 1 -o '{}'", path.string())));
    ASSERT_EQ(made.exit_code, 0) << made.output;
  }
  EXPECT_TRUE(read_text(first) == read_text(second)) << "two exports of seed 1 differ in bytes";
}

TEST(ExportScript, RejectsBadArguments) {
  if (!python_has("torch")) LIDARPR_SKIP() << python_binary() << " has no torch";
  TempDir dir;
  const auto no_preset =
      run_command(export_command(fmt::format("--random-init -o '{}'", (dir / "x.pt").string())));
  EXPECT_NE(no_preset.exit_code, 0);
  EXPECT_THAT(no_preset.output, HasSubstr("--random-init needs --preset"));
  const auto bad_size = run_command(export_command(fmt::format(
      "--random-init --preset tiny --check-sizes 50x64 -o '{}'", (dir / "x.pt").string())));
  EXPECT_NE(bad_size.exit_code, 0);
  EXPECT_THAT(bad_size.output, HasSubstr("must be positive multiples of 16"));
  const auto missing = run_command(export_command(
      fmt::format("--weights '{}' -o '{}'", (dir / "none.pth").string(), (dir / "x.pt").string())));
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_THAT(missing.output, HasSubstr("does not exist"));
  EXPECT_FALSE(std::filesystem::exists(dir / "x.pt"));
}

TEST(ExportScript, LoadsAStateDictStrictlyAndChecksBiasMask) {
  if (!python_has("torch")) LIDARPR_SKIP() << python_binary() << " has no torch";
  TempDir dir;
  // A state_dict with the official key layout (saved from the script's own module, as the
  // official checkpoint cannot be downloaded here); one with a NaN bias_mask must be refused.
  const auto script_dir = (source_dir() / "scripts").string();
  const auto made = run_command(fmt::format(
      "cd '{}' && '{}' -c \"import torch, export_dinov3 as e; m = e.DinoVisionTransformer('tiny'); "
      "e.random_init(m, 1); sd = m.state_dict(); sd['rope_embed.periods'] = "
      "sd['rope_embed.periods'] * 1.5; "
      "torch.save(sd, '{}'); sd['blocks.1.attn.qkv.bias_mask'][:] = float('nan'); torch.save(sd, "
      "'{}')\"",
      script_dir, python_binary(), (dir / "good.pth").string(), (dir / "nan.pth").string()));
  ASSERT_EQ(made.exit_code, 0) << made.output;
  const auto good = run_command(export_command(fmt::format(
      "--weights '{}' -o '{}'", (dir / "good.pth").string(), (dir / "good.pt").string())));
  ASSERT_EQ(good.exit_code, 0) << good.output;
  EXPECT_THAT(good.output, HasSubstr("arch tiny"));
  EXPECT_THAT(good.output, HasSubstr("RoPE periods [1.5, "));  // taken from the checkpoint
  const auto nan = run_command(export_command(fmt::format(
      "--weights '{}' -o '{}'", (dir / "nan.pth").string(), (dir / "nan.pt").string())));
  EXPECT_NE(nan.exit_code, 0);
  EXPECT_THAT(nan.output,
              HasSubstr("blocks.1.attn.qkv.bias_mask holds 192 values that are not 0/1"));
  const auto wrong_preset = run_command(
      export_command(fmt::format("--weights '{}' --preset vitb16 -o '{}'",
                                 (dir / "good.pth").string(), (dir / "w.pt").string())));
  EXPECT_NE(wrong_preset.exit_code, 0);
  EXPECT_THAT(wrong_preset.output, HasSubstr("--preset vitb16 but the weights are tiny"));
}

TEST(ExportScript, DropsExactlyTheTrainingOnlyKeysAndDetectsTheHeadCount) {
  if (!python_has("torch")) LIDARPR_SKIP() << python_binary() << " has no torch";
  TempDir dir;
  // The SAT-493M ViT-L checkpoint carries local_cls_norm.* (training only): dropped with a
  // line saying so. Any other unexpected key still fails the strict load; RoPE periods of
  // another length mean another head count, which no preset has.
  const auto script_dir = (source_dir() / "scripts").string();
  const auto made = run_command(fmt::format(
      "cd '{}' && '{}' -c \"import torch, export_dinov3 as e; m = e.DinoVisionTransformer('tiny'); "
      "e.random_init(m, 2); sd = m.state_dict(); sd['local_cls_norm.weight'] = torch.ones(64); "
      "sd['local_cls_norm.bias'] = torch.zeros(64); torch.save(sd, '{}'); "
      "sd['head.weight'] = torch.ones(3); torch.save(sd, '{}'); del sd['head.weight']; "
      "sd['rope_embed.periods'] = torch.ones(4); torch.save(sd, '{}')\"",
      script_dir, python_binary(), (dir / "sat.pth").string(), (dir / "extra.pth").string(),
      (dir / "heads.pth").string()));
  ASSERT_EQ(made.exit_code, 0) << made.output;
  const auto sat = run_command(export_command(fmt::format(
      "--weights '{}' -o '{}'", (dir / "sat.pth").string(), (dir / "sat.pt").string())));
  ASSERT_EQ(sat.exit_code, 0) << sat.output;
  EXPECT_THAT(sat.output, HasSubstr("dropped 2 training-only keys not used at inference: "
                                    "local_cls_norm.bias, local_cls_norm.weight"));
  EXPECT_THAT(sat.output, HasSubstr("arch tiny"));
  const auto extra = run_command(export_command(fmt::format(
      "--weights '{}' -o '{}'", (dir / "extra.pth").string(), (dir / "extra.pt").string())));
  EXPECT_NE(extra.exit_code, 0);
  EXPECT_THAT(extra.output, HasSubstr("head.weight"));
  EXPECT_FALSE(std::filesystem::exists(dir / "extra.pt"));
  const auto heads = run_command(export_command(fmt::format(
      "--weights '{}' -o '{}'", (dir / "heads.pth").string(), (dir / "heads.pt").string())));
  EXPECT_NE(heads.exit_code, 0);
  EXPECT_THAT(heads.output,
              HasSubstr("no preset has embed_dim 64, depth 2, 4 heads (head_dim 16)"));
}

}  // namespace
