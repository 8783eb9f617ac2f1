// model.precision: the backbone's Linear layers in bf16 and int8, checked against
// references written from the definitions (dynamic quantization: PyTorch's
// quantize_dynamic documentation and observer code; bfloat16: the top 16 bits of float32,
// rounded to nearest even), and end to end on the tiny backbone.
#include "model/reduced_precision.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <initializer_list>
#include <vector>

#include "model/backbone.h"
#include "model/compute_threads.h"
#include "model/model_fixture.h"
#include "model/place_model.h"
#include "support/error_matchers.h"
#include "support/test_support.h"

namespace {

using lidarpr::model::Precision;
using lidarpr::model::ReducedPrecisionBackbone;
using ::testing::HasSubstr;

/// A scripted module with one Linear layer `fc` (weight [out, in], bias [out]) whose
/// forward_tokens returns (fc(x), fc(x)).
torch::jit::Module one_linear(const at::Tensor& weight, const at::Tensor& bias) {
  torch::jit::Module fc("Fc");
  fc.register_parameter("weight", weight, false);
  fc.register_parameter("bias", bias, false);
  fc.define(R"(
def forward(self, x):
    return torch.linear(x, self.weight, self.bias)
)");
  torch::jit::Module parent("OneLinear");
  parent.register_module("fc", fc);
  parent.define(R"(
def forward_tokens(self, x):
    y = self.fc.forward(x)
    return (y, y)
)");
  return parent;
}

double min_cosine(const at::Tensor& a, const at::Tensor& b) {
  return torch::nn::functional::cosine_similarity(
             a, b, torch::nn::functional::CosineSimilarityFuncOptions().dim(1))
      .min()
      .item<double>();
}

at::Tensor first_output(ReducedPrecisionBackbone& reduced, const at::Tensor& x) {
  return reduced.forward_tokens(x).toTupleRef().elements()[0].toTensor();
}

/// Dynamic int8 Linear from its definition, in double: the input quantized per tensor to
/// uint8 over [min(x, 0), max(x, 0)] (scale = range / 255, zero point = round(-min /
/// scale)), the weight per output channel to int8, symmetric (scale = max |w| / 127), the
/// integer products summed exactly and scaled back, the bias added.
std::vector<double> dynamic_int8_reference(const std::vector<float>& x, std::int64_t rows,
                                           const std::vector<float>& w, std::int64_t out,
                                           const std::vector<float>& b) {
  const std::int64_t in = static_cast<std::int64_t>(w.size()) / out;
  double lo = 0.0, hi = 0.0;
  for (float v : x) {
    lo = std::min(lo, static_cast<double>(v));
    hi = std::max(hi, static_cast<double>(v));
  }
  const double x_scale = (hi - lo) / 255.0;
  const double zero = std::clamp(std::nearbyint(-lo / x_scale), 0.0, 255.0);
  std::vector<double> xq(x.size());
  for (std::size_t i = 0; i < x.size(); ++i)
    xq[i] = std::clamp(std::nearbyint(x[i] / x_scale) + zero, 0.0, 255.0) - zero;
  std::vector<double> y(static_cast<std::size_t>(rows * out));
  for (std::int64_t o = 0; o < out; ++o) {
    double w_max = 0.0;
    for (std::int64_t k = 0; k < in; ++k)
      w_max = std::max(w_max, std::abs(static_cast<double>(w[o * in + k])));
    const double w_scale = w_max / 127.0;
    for (std::int64_t r = 0; r < rows; ++r) {
      double sum = 0.0;
      for (std::int64_t k = 0; k < in; ++k) {
        const double wq = std::clamp(std::nearbyint(w[o * in + k] / w_scale), -128.0, 127.0);
        sum += xq[r * in + k] * wq;
      }
      y[r * out + o] = sum * x_scale * w_scale + b[o];
    }
  }
  return y;
}

std::vector<float> values(const at::Tensor& t) {
  const auto c = t.to(torch::kFloat32).contiguous();
  return {c.data_ptr<float>(), c.data_ptr<float>() + c.numel()};
}

/// float32 rounded to bfloat16 (nearest, ties to even), as a float.
float to_bf16(float v) {
  std::uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  bits += 0x7FFFu + ((bits >> 16) & 1u);
  bits &= 0xFFFF0000u;
  float out;
  std::memcpy(&out, &bits, sizeof out);
  return out;
}

TEST(ReducedPrecision, Int8LinearIsDynamicQuantizationByItsDefinition) {
  torch::manual_seed(3);
  const std::int64_t rows = 7, in = 48, out = 24;
  const auto w = torch::randn({out, in}) * 0.2;
  const auto b = torch::randn({out});
  const auto x = torch::randn({1, rows, in}) + 0.3;
  auto module = one_linear(w, b);
  ReducedPrecisionBackbone reduced(module, Precision::kInt8, c10::Device(c10::kCPU), "one.pt");
  EXPECT_THAT(reduced.layer_names(), ::testing::ElementsAre("fc"));
  const auto y = values(first_output(reduced, x));
  const auto reference = dynamic_int8_reference(values(x), rows, values(w), out, values(b));
  const auto exact = values(torch::linear(x, w, b));
  double worst = 0.0, quantization_error = 0.0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    worst = std::max(worst, std::abs(y[i] - reference[i]));
    quantization_error = std::max(quantization_error, std::abs(exact[i] - reference[i]));
  }
  // int8 arithmetic, not float32: the quantization error is visible, and the result is the
  // reference's to float32 rounding.
  EXPECT_GT(quantization_error, 1e-3);
  EXPECT_LT(worst, 1e-4) << "quantization error " << quantization_error;
}

TEST(ReducedPrecision, Bf16LinearRoundsInputsAndWeightsToBfloat16) {
  torch::manual_seed(4);
  const std::int64_t rows = 5, in = 32, out = 16;
  const auto w = torch::randn({out, in});
  const auto b = torch::randn({out});
  const auto x = torch::randn({1, rows, in});
  auto module = one_linear(w, b);
  ReducedPrecisionBackbone reduced(module, Precision::kBFloat16, c10::Device(c10::kCPU), "one.pt");
  const auto y = first_output(reduced, x);
  EXPECT_EQ(y.scalar_type(), torch::kBFloat16);  // autocast's output of a bf16 product
  const auto xv = values(x), wv = values(w), bv = values(b), yv = values(y);
  double worst = 0.0, unrounded = 0.0;
  for (std::int64_t r = 0; r < rows; ++r) {
    for (std::int64_t o = 0; o < out; ++o) {
      double sum = 0.0, exact = 0.0;
      for (std::int64_t k = 0; k < in; ++k) {
        sum += static_cast<double>(to_bf16(xv[r * in + k])) * to_bf16(wv[o * in + k]);
        exact += static_cast<double>(xv[r * in + k]) * wv[o * in + k];
      }
      const double reference = to_bf16(static_cast<float>(sum + to_bf16(bv[o])));
      worst = std::max(worst, std::abs(yv[r * out + o] - reference) / (1.0 + std::abs(reference)));
      unrounded = std::max(unrounded, std::abs(exact + bv[o] - reference));
    }
  }
  EXPECT_GT(unrounded, 1e-3);  // bf16 rounding is visible against float32
  EXPECT_LT(worst, 1e-2);      // and matches the reference to one bf16 step of the output
}

TEST(ReducedPrecision, Int8IsRefusedOffTheCpu) {
  auto module = one_linear(torch::randn({4, 4}), torch::zeros({4}));
  const auto message = lidarpr::testing::message_of([&] {
    ReducedPrecisionBackbone reduced(module, Precision::kInt8, c10::Device(c10::kCUDA, 0),
                                     "one.pt");
  });
  EXPECT_THAT(message, HasSubstr("model.precision int8 runs on the CPU only"));
  EXPECT_THAT(message, HasSubstr("bf16"));
}

TEST(ReducedPrecision, AModuleWithoutLinearLayersIsRefusedNamingTheFile) {
  torch::jit::Module plain("Plain");
  plain.define("def forward_tokens(self, x):\n    return (x, x)\n");
  const auto message = lidarpr::testing::message_of([&] {
    ReducedPrecisionBackbone reduced(plain, Precision::kBFloat16, c10::Device(c10::kCPU),
                                     "plain.pt");
  });
  EXPECT_THAT(message, HasSubstr("'plain.pt' has no Linear layer"));
}

TEST(ReducedPrecision, TheCopyLeavesTheFloat32ModuleAndFollowsItsWeights) {
  torch::manual_seed(5);
  const auto w = torch::randn({8, 8});
  auto module = one_linear(w, torch::zeros({8}));
  ReducedPrecisionBackbone reduced(module, Precision::kInt8, c10::Device(c10::kCPU), "one.pt");
  const auto x = torch::randn({1, 3, 8});
  // The float32 module still multiplies in float32 by its own weight.
  const auto fp32 = module.get_method("forward_tokens")({x}).toTupleRef().elements()[0].toTensor();
  EXPECT_TRUE(torch::allclose(fp32, torch::linear(x, w, torch::zeros({8}))));
  EXPECT_EQ(reduced.refresh(), 0U);
  // A new weight (a LoRA merge sets one): re-derived once, then kept.
  torch::jit::Module(module.attr("fc").toObject()).setattr("weight", -w);
  EXPECT_EQ(reduced.refresh(), 1U);
  EXPECT_EQ(reduced.refresh(), 0U);
  const auto negated = first_output(reduced, x);
  EXPECT_GT(min_cosine(negated.flatten(1), -fp32.flatten(1)), 0.999);
}

/// The tiny model with a GeM head (no k-means to run first).
lidarpr::model::ModelConfig tiny_gem_config(const std::filesystem::path& backbone) {
  auto config = lidarpr::model::testing::tiny_config(backbone);
  config.head.type = lidarpr::model::HeadType::kGem;
  return config;
}

TEST(ReducedPrecision, TinyPlaceModelDescribesCloseToFloat32InEveryPrecision) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 0);
  auto config = tiny_gem_config(backbone);
  torch::manual_seed(6);
  const auto images = torch::rand({4, 3, 64, 96});
  lidarpr::model::PlaceModel fp32(config, 11);
  const auto reference = fp32.describe(images);
  for (const auto precision : {Precision::kBFloat16, Precision::kInt8}) {
    config.precision = precision;
    lidarpr::model::PlaceModel reduced(config, 11);
    EXPECT_EQ(reduced.backbone().inference_precision(), precision);
    const auto descriptors = reduced.describe(images);
    EXPECT_GT(min_cosine(descriptors, reference), 0.99);
    EXPECT_GT((descriptors - reference).abs().max().item<double>(), 1e-6)
        << "the reduced precision is not used";
    // Training's forward stays float32.
    reduced.train();
    fp32.train();
    torch::NoGradGuard no_grad;
    EXPECT_TRUE(torch::allclose(reduced.forward(images), fp32.forward(images), 1e-5, 1e-6));
    fp32.eval();
  }
}

/// Adds the same seeded noise of `scale` to every LoRA parameter of each model (models of
/// one config: their parameters come in the same order and shapes).
void nudge_lora_alike(std::initializer_list<lidarpr::model::PlaceModel*> models, std::uint64_t seed,
                      double scale) {
  torch::NoGradGuard no_grad;
  for (auto* model : models) {
    torch::manual_seed(seed);
    for (auto& p : model->lora_parameters()) p.add_(torch::randn_like(p) * scale);
  }
}

TEST(ReducedPrecision, ALoraStepReachesTheInt8Weights) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 0);
  auto config = tiny_gem_config(backbone);
  torch::manual_seed(7);
  const auto images = torch::rand({2, 3, 64, 64});
  lidarpr::model::PlaceModel fp32(config, 12);
  config.precision = Precision::kInt8;
  lidarpr::model::PlaceModel int8(config, 12);
  const auto before = int8.describe(images);
  // The same LoRA update in both models (B was zero: the adapters start as the identity).
  nudge_lora_alike({&fp32, &int8}, 8, 0.05);
  const auto after = int8.describe(images);
  const auto fp32_after = fp32.describe(images);
  EXPECT_GT((after - before).abs().max().item<double>(), 1e-3);
  EXPECT_GT(min_cosine(after, fp32_after), 0.99);
}

// A LoRA-adapted layer that stays float32 (the patch embedding's convolution, which the
// quickstart's random backbone adapts): the reduced copy takes its merged weight over.
TEST(ReducedPrecision, TheCopyFollowsALoraAdaptedPatchEmbedding) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 0);
  auto config = tiny_gem_config(backbone);
  config.lora.targets = "patch_embed.proj";
  torch::manual_seed(9);
  const auto images = torch::rand({2, 3, 64, 64});
  lidarpr::model::PlaceModel fp32(config, 13);
  config.precision = Precision::kBFloat16;
  lidarpr::model::PlaceModel bf16(config, 13);
  const auto before = fp32.describe(images);
  EXPECT_GT(min_cosine(bf16.describe(images), before), 0.99);
  nudge_lora_alike({&fp32, &bf16}, 10, 0.5);
  const auto after = fp32.describe(images);
  ASSERT_LT(min_cosine(after, before), 0.98) << "the update must move the descriptors";
  const auto reduced = bf16.describe(images);
  EXPECT_GT(min_cosine(reduced, after), 0.99);
}

}  // namespace

namespace {

TEST(ComputeThreads, ThePoolOfThePrecisionsProductsGetsTheCores) {
  const int intra_before = torch::get_num_threads();
  const int openblas_before = lidarpr::model::openblas_threads();
  const bool openblas = openblas_before > 0;
  lidarpr::model::set_compute_threads(2, Precision::kInt8);
  EXPECT_EQ(torch::get_num_threads(), 2);
  EXPECT_EQ(lidarpr::model::openblas_threads(), openblas ? 1 : 0);
  lidarpr::model::set_compute_threads(2, Precision::kFloat32);
  // float32 multiplies in OpenBLAS where LibTorch is built on it (Debian's).
  EXPECT_EQ(torch::get_num_threads(), openblas ? 1 : 2);
  EXPECT_EQ(lidarpr::model::openblas_threads(), openblas ? 2 : 0);
  lidarpr::model::set_compute_threads(1, Precision::kBFloat16);
  EXPECT_EQ(torch::get_num_threads(), 1);
  EXPECT_EQ(lidarpr::model::openblas_threads(), openblas ? 1 : 0);
  EXPECT_THAT(lidarpr::testing::message_of(
                  [] { lidarpr::model::set_compute_threads(0, Precision::kFloat32); }),
              HasSubstr("model.threads is 0, expected >= 1"));
  if (openblas) lidarpr::model::set_compute_threads(openblas_before, Precision::kFloat32);
  torch::set_num_threads(intra_before);
}

}  // namespace
