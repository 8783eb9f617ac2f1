// Backbone loading and its contract checks; device selection.
#include "model/backbone.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/checksum.h"
#include "core/error.h"
#include "model/device.h"
#include "model/model_fixture.h"
#include "support/error_matchers.h"
#include "support/test_support.h"

namespace {

using lidarpr::Error;
using lidarpr::model::Backbone;
using lidarpr::testing::TempDir;
using ::testing::HasSubstr;

std::string load_error(const std::filesystem::path& path) {
  return lidarpr::testing::message_of([&] { Backbone backbone(path, c10::Device(c10::kCPU)); });
}

/// Deliberately broken backbones, scripted in one Python run and cached in the build folder.
const char* kBrokenModules = R"(import os, sys, torch
from typing import Tuple
folder = sys.argv[1]

def save(module, name):
    temp = os.path.join(folder, name + '.tmp%d' % os.getpid())
    torch.jit.save(torch.jit.script(module), temp)
    os.replace(temp, os.path.join(folder, name))

class Plain(torch.nn.Module):
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x

class Base(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.patch_size = 16
        self.embed_dim = 8
        self.mean = [0.485, 0.456, 0.406]
        self.std = [0.229, 0.224, 0.225]
        self.arch = 'broken'

class WrongSize(Base):
    # Keeps the register tokens in the map, like the paper's code: one spatial cell too many.
    @torch.jit.export
    def forward_tokens(self, x: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor]:
        return torch.zeros(x.shape[0], 8), torch.zeros(x.shape[0], 8, 2, 4)
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.forward_tokens(x)[1]

class WrongChannels(Base):
    @torch.jit.export
    def forward_tokens(self, x: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor]:
        return torch.zeros(x.shape[0], 7), torch.zeros(x.shape[0], 8, 2, 3)
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.forward_tokens(x)[1]

class Raises(Base):
    @torch.jit.export
    def forward_tokens(self, x: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor]:
        y = x.view(-1, 5)
        return y, y
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.forward_tokens(x)[1]

save(Plain(), 'plain.pt')
save(WrongSize(), 'wrong_size.pt')
save(WrongChannels(), 'channels.pt')
save(Raises(), 'raises.pt')
temp = os.path.join(folder, 'state_dict.pth.tmp%d' % os.getpid())
torch.save({'cls_token': torch.zeros(1, 1, 8)}, temp)
os.replace(temp, os.path.join(folder, 'state_dict.pth'))  # written last: marks the set complete
)";

std::filesystem::path broken_folder() {
  return std::filesystem::path(LIDARPR_MODEL_TEST_DIR) /
         ("broken-" + lidarpr::hex64(lidarpr::checksum64(kBrokenModules)));
}

/// Python is only needed (and its torch import paid) when the cached set is absent.
bool broken_modules_available() {
  return std::filesystem::exists(broken_folder() / "state_dict.pth") ||
         lidarpr::testing::python_has("torch");
}

#define LIDARPR_REQUIRE_BROKEN_MODULES()                       \
  if (!broken_modules_available())                             \
  LIDARPR_SKIP() << "no torch in Python to script the broken " \
                    "modules"

std::filesystem::path broken_module(const std::string& name) {
  const auto folder = broken_folder();
  if (!std::filesystem::exists(folder / "state_dict.pth")) {
    std::filesystem::create_directories(folder);
    TempDir dir;
    const auto script = dir.write("broken.py", kBrokenModules);
    const auto result = lidarpr::testing::run_command(fmt::format(
        "'{}' '{}' '{}'", lidarpr::testing::python_binary(), script.string(), folder.string()));
    EXPECT_EQ(result.exit_code, 0) << result.output;
  }
  return folder / name;
}

TEST(Backbone, LoadsTheTinyExportAndReadsItsContract) {
  LIDARPR_REQUIRE_TINY_BACKBONE(path, 1);
  Backbone backbone(path, c10::Device(c10::kCPU));
  const auto& info = backbone.info();
  EXPECT_EQ(info.arch, "tiny");
  EXPECT_EQ(info.patch_size, 16);
  EXPECT_EQ(info.embed_dim, 64);
  ASSERT_EQ(info.mean.size(), 3u);
  EXPECT_DOUBLE_EQ(info.mean[0], 0.485);
  EXPECT_DOUBLE_EQ(info.std[2], 0.225);
  EXPECT_EQ(info.parameter_count, 149952);  // printed by the export script
  EXPECT_NE(info.checksum, 0u);
  for (const auto& p : backbone.module().parameters()) EXPECT_FALSE(p.requires_grad());

  torch::NoGradGuard no_grad;
  const auto tokens = backbone.forward(torch::randn({2, 3, 96, 512}));
  EXPECT_EQ(tokens.cls.sizes(), (std::vector<int64_t>{2, 64}));
  EXPECT_EQ(tokens.patch_map.sizes(), (std::vector<int64_t>{2, 64, 6, 32}));
  // Final LayerNorm (weight 1, bias 0 in the random init): each token has mean 0, variance 1.
  const auto token = tokens.patch_map.index({0, torch::indexing::Slice(), 3, 7});
  EXPECT_NEAR(token.mean().item<double>(), 0.0, 1e-4);
  EXPECT_NEAR(token.var(false).item<double>(), 1.0, 1e-2);
}

TEST(Backbone, NonFiniteWeightsAreRefusedNamingTheTensor) {
  LIDARPR_REQUIRE_TINY_BACKBONE(path, 1);
  TempDir dir;
  auto module = torch::jit::load(path.string());
  std::string poisoned;
  {
    torch::NoGradGuard no_grad;
    for (const auto& parameter : module.named_parameters()) {
      if (parameter.name.find("blocks") == std::string::npos) continue;
      parameter.value.view(-1)[3] = std::nan("");  // what a diverged pretraining leaves
      poisoned = parameter.name;
      break;
    }
  }
  ASSERT_FALSE(poisoned.empty());
  const auto file = dir / "nan.pt";
  module.save(file.string());
  const std::string message = load_error(file);
  EXPECT_THAT(message, HasSubstr("holds non-finite weights (NaN or infinity) in 1 tensor(s), "
                                 "the first '" +
                                 poisoned + "'"));
  EXPECT_THAT(message, HasSubstr("nan.pt"));
}

TEST(Backbone, MissingFileIsReported) {
  TempDir dir;
  const auto message = load_error(dir / "absent.pt");
  EXPECT_THAT(message, HasSubstr("absent.pt' does not exist"));
  EXPECT_THAT(message, HasSubstr("scripts/export_dinov3.py"));
}

TEST(Backbone, FileThatIsNotTorchScriptIsReported) {
  TempDir dir;
  const auto message = load_error(dir.write("weights.pth", "this is not a zip archive"));
  EXPECT_THAT(message, HasSubstr("weights.pth' is not a TorchScript file"));
  EXPECT_THAT(message, HasSubstr("must first be exported with scripts/export_dinov3.py"));
}

TEST(Backbone, StateDictInsteadOfTorchScriptIsReported) {
  LIDARPR_REQUIRE_BROKEN_MODULES();
  EXPECT_THAT(load_error(broken_module("state_dict.pth")),
              HasSubstr("state_dict.pth' is not a TorchScript file"));
}

TEST(Backbone, ModuleWithoutContractAttributesIsReported) {
  LIDARPR_REQUIRE_BROKEN_MODULES();
  const auto message = load_error(broken_module("plain.pt"));
  EXPECT_THAT(message, HasSubstr("breaks the lidarpr backbone contract"));
  EXPECT_THAT(message, HasSubstr("no attribute 'patch_size'"));
}

TEST(Backbone, WrongPatchMapSizeIsReported) {
  LIDARPR_REQUIRE_BROKEN_MODULES();
  const auto message = load_error(broken_module("wrong_size.pt"));
  EXPECT_THAT(message, HasSubstr("the patch map of a [1, 3, 32, 48] input has shape [1, 8, 2, 4]"));
  EXPECT_THAT(message, HasSubstr("expected [1, 8, 2, 3]"));
}

TEST(Backbone, WrongChannelCountAndFailingForwardAreReported) {
  LIDARPR_REQUIRE_BROKEN_MODULES();
  EXPECT_THAT(
      load_error(broken_module("channels.pt")),
      HasSubstr("the CLS token of a [1, 3, 32, 48] input has shape [1, 7], expected [1, 8]"));
  const auto message = load_error(broken_module("raises.pt"));
  EXPECT_THAT(
      message,
      HasSubstr("forward_tokens on a [1, 3, 32, 48] input failed: RuntimeError: shape '[-1, 5]' "
                "is invalid"));
}

TEST(Device, ResolvesNamesAndRejectsUnavailableOnes) {
  using lidarpr::model::resolve_device;
  EXPECT_TRUE(resolve_device("cpu").is_cpu());
  const bool cuda = torch::cuda::is_available();
  EXPECT_EQ(resolve_device("auto").is_cuda(), cuda);
  try {
    resolve_device("gpu");
    FAIL() << "no error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(),
                HasSubstr("model.device is 'gpu', expected auto, cpu, cuda or cuda:N"));
  }
  if (!cuda) {
    try {
      resolve_device("cuda:0");
      FAIL() << "no error";
    } catch (const Error& error) {
      EXPECT_THAT(error.what(),
                  HasSubstr("model.device is 'cuda:0' but this LibTorch sees no CUDA device"));
    }
  } else {
    EXPECT_TRUE(resolve_device("cuda").is_cuda());
    try {
      resolve_device("cuda:99");
      FAIL() << "no error";
    } catch (const Error& error) {
      EXPECT_THAT(error.what(), HasSubstr("model.device is 'cuda:99' but only"));
    }
  }
}

}  // namespace
