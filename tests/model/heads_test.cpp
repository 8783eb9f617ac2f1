// Heads against straightforward reference implementations; k-means; whitening.
#include "model/heads.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "model/kmeans.h"

namespace {

using ::testing::HasSubstr;
using namespace lidarpr::model;
using lidarpr::Rng;

/// Plain loops over a [C, h, w] map, in double precision.
std::vector<double> reference_netvlad(const at::Tensor& map, const at::Tensor& weight,
                                      const at::Tensor& bias, const at::Tensor& centroids) {
  const auto m = map.to(torch::kFloat64);
  const auto w = weight.to(torch::kFloat64);
  const auto b = bias.to(torch::kFloat64);
  const auto c = centroids.to(torch::kFloat64);
  const std::int64_t channels = m.size(0), n = m.size(1) * m.size(2), k = c.size(0);
  std::vector<std::vector<double>> x(static_cast<std::size_t>(n), std::vector<double>(channels));
  for (std::int64_t i = 0; i < n; ++i) {
    double norm = 0;
    for (std::int64_t d = 0; d < channels; ++d) {
      x[i][d] = m[d][i / m.size(2)][i % m.size(2)].item<double>();
      norm += x[i][d] * x[i][d];
    }
    for (auto& v : x[i]) v /= std::sqrt(norm);
  }
  std::vector<double> vlad(static_cast<std::size_t>(k * channels), 0.0);
  for (std::int64_t i = 0; i < n; ++i) {
    std::vector<double> logits(k);
    double top = -1e300;
    for (std::int64_t j = 0; j < k; ++j) {
      logits[j] = b[j].item<double>();
      for (std::int64_t d = 0; d < channels; ++d) logits[j] += w[j][d].item<double>() * x[i][d];
      top = std::max(top, logits[j]);
    }
    double sum = 0;
    for (auto& l : logits) sum += (l = std::exp(l - top));
    for (std::int64_t j = 0; j < k; ++j) {
      for (std::int64_t d = 0; d < channels; ++d) {
        vlad[j * channels + d] += logits[j] / sum * (x[i][d] - c[j][d].item<double>());
      }
    }
  }
  for (std::int64_t j = 0; j < k; ++j) {
    double norm = 0;
    for (std::int64_t d = 0; d < channels; ++d)
      norm += vlad[j * channels + d] * vlad[j * channels + d];
    for (std::int64_t d = 0; d < channels; ++d) vlad[j * channels + d] /= std::sqrt(norm);
  }
  double total = 0;
  for (double v : vlad) total += v * v;
  for (double& v : vlad) v /= std::sqrt(total);
  return vlad;
}

void expect_near(const at::Tensor& actual, const std::vector<double>& expected, double tolerance) {
  ASSERT_EQ(actual.numel(), static_cast<std::int64_t>(expected.size()));
  const auto a = actual.to(torch::kFloat64).contiguous();
  for (std::size_t i = 0; i < expected.size(); ++i) {
    ASSERT_NEAR(a.data_ptr<double>()[i], expected[i], tolerance) << "at " << i;
  }
}

TEST(NetVlad, MatchesAReferenceImplementation) {
  torch::manual_seed(1);
  NetVladHead head(6, 4);
  torch::NoGradGuard no_grad;
  head.assign_weight().copy_(torch::randn({4, 6}) * 3.0);
  head.assign_bias().copy_(torch::randn({4}));
  head.centroids().copy_(torch::randn({4, 6}) * 0.3);
  head.set_initialized();
  BackboneTokens tokens;
  tokens.patch_map = torch::randn({2, 6, 3, 5});
  const auto out = head.forward(tokens);
  ASSERT_EQ(out.sizes(), (std::vector<int64_t>{2, 24}));
  EXPECT_EQ(head.output_dim(), 24);
  for (int b = 0; b < 2; ++b) {
    expect_near(out[b],
                reference_netvlad(tokens.patch_map[b], head.assign_weight(), head.assign_bias(),
                                  head.centroids()),
                1e-5);
  }
}

TEST(NetVlad, RefusesToRunBeforeInitialisation) {
  NetVladHead head(6, 4);
  BackboneTokens tokens;
  tokens.patch_map = torch::randn({1, 6, 2, 2});
  try {
    head.forward(tokens);
    FAIL() << "no error";
  } catch (const lidarpr::Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("NetVLAD head has not been initialised"));
  }
}

TEST(NetVlad, KmeansInitialisationSetsCentroidsAndAssignment) {
  // Four well separated directions with noise: k-means must find them.
  torch::manual_seed(2);
  const auto centres = torch::nn::functional::normalize(
      torch::randn({4, 8}), torch::nn::functional::NormalizeFuncOptions().dim(1));
  const auto labels = torch::arange(400) % 4;
  const auto features =
      (centres.index({labels}) + 0.02 * torch::randn({400, 8})) * 5.0;  // scale is normalised away
  NetVladHead head(8, 4);
  Rng rng(1024);
  head.initialize(features, 20, rng);
  EXPECT_FALSE(head.needs_initialization());
  // Each true centre has a learned centroid within the noise level.
  for (int j = 0; j < 4; ++j) {
    const auto d = (head.centroids() - centres[j]).norm(2, 1).min().item<double>();
    EXPECT_LT(d, 0.02);
  }
  // Assignment = softmax(-alpha |x - c_k|^2): w = 2 alpha c, b = -alpha |c|^2.
  EXPECT_GT(head.alpha(), 0.0);
  EXPECT_TRUE(torch::allclose(head.assign_weight(), 2.0 * head.alpha() * head.centroids()));
  EXPECT_TRUE(torch::allclose(head.assign_bias(), -head.alpha() * head.centroids().pow(2).sum(1)));
  // The nearest centroid gets ~100x the weight of the second (alpha's definition), so a
  // feature at a centre is assigned to it with probability > 0.9.
  BackboneTokens tokens;
  tokens.patch_map = centres[0].view({1, 8, 1, 1});
  const auto x = centres[0].view({1, 8});
  const auto logits = torch::matmul(x, head.assign_weight().t()) + head.assign_bias();
  EXPECT_GT(torch::softmax(logits, 1).max().item<double>(), 0.9);
  // Same seed, same initialisation.
  NetVladHead again(8, 4);
  Rng rng2(1024);
  again.initialize(features, 20, rng2);
  EXPECT_TRUE(torch::equal(again.centroids(), head.centroids()));
}

TEST(Kmeans, RecoversClustersDeterministicallyAndChecksInput) {
  torch::manual_seed(4);
  const auto centres = torch::tensor({{0.0f, 0.0f}, {10.0f, 0.0f}, {0.0f, 10.0f}});
  const auto labels = torch::arange(300) % 3;
  const auto points = centres.index({labels}) + 0.5 * torch::randn({300, 2});
  Rng rng(7);
  const auto found = kmeans(points, 3, 30, rng);
  const auto assignment = nearest_centroid(points, found);
  // Every true cluster maps to one found cluster (a permutation).
  for (int j = 0; j < 3; ++j) {
    const auto members = assignment.index({labels == j});
    EXPECT_TRUE(torch::all(members == members[0]).item<bool>());
    EXPECT_LT((found[members[0].item<int64_t>()] - centres[j]).norm().item<double>(), 0.3);
  }
  Rng rng_again(7);
  EXPECT_TRUE(torch::equal(kmeans(points, 3, 30, rng_again), found));
  // Degenerate: identical points, k = N.
  Rng rng3(1);
  const auto same = kmeans(torch::ones({3, 2}), 3, 5, rng3);
  EXPECT_TRUE(torch::equal(same, torch::ones({3, 2})));
  try {
    Rng rng4(1);
    kmeans(points.slice(0, 0, 2), 3, 5, rng4);
    FAIL() << "no error";
  } catch (const lidarpr::Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("got 2 points for 3 clusters"));
  }
}

TEST(MeanStd, IsTheSpatialMeanAndStdOfEachChannel) {
  torch::manual_seed(5);
  MeanStdHead head(4);
  BackboneTokens tokens;
  tokens.patch_map = torch::randn({2, 4, 3, 5}) * 2.0 + 1.0;
  const auto out = head.forward(tokens);
  ASSERT_EQ(out.sizes(), (std::vector<int64_t>{2, 8}));
  for (int b = 0; b < 2; ++b) {
    std::vector<double> expected;
    std::vector<double> sigmas;
    for (int c = 0; c < 4; ++c) {
      double sum = 0, sq = 0;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 5; ++j) sum += tokens.patch_map[b][c][i][j].item<double>();
      }
      const double mean = sum / 15;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 5; ++j)
          sq += std::pow(tokens.patch_map[b][c][i][j].item<double>() - mean, 2);
      }
      expected.push_back(mean);
      sigmas.push_back(std::sqrt(sq / 15));
    }
    expected.insert(expected.end(), sigmas.begin(), sigmas.end());
    double norm = 0;
    for (double v : expected) norm += v * v;
    for (double& v : expected) v /= std::sqrt(norm);
    expect_near(out[b], expected, 1e-5);
  }
  // A constant channel has sigma 0 (not NaN) and a finite gradient.
  BackboneTokens constant;
  constant.patch_map = torch::ones({1, 4, 2, 2}).requires_grad_(true);
  const auto d = head.forward(constant);
  d.sum().backward();
  EXPECT_TRUE(torch::isfinite(constant.patch_map.grad()).all().item<bool>());
  EXPECT_NEAR(d[0][4].item<double>(), 0.0, 1e-5);
}

TEST(Gem, MatchesTheGeneralisedMean) {
  GemConfig config;
  config.p = 3.0;
  GemHead head(3, config);
  BackboneTokens tokens;
  tokens.patch_map =
      torch::tensor({1.0f, 2.0f, -1.0f, 4.0f}).view({1, 1, 2, 2}).repeat({1, 3, 1, 1});
  tokens.patch_map.index_put_({0, 2}, 0.5);
  const auto out = head.forward(tokens);
  const double g = std::cbrt((1 + 8 + 1e-18 + 64) / 4.0);  // -1 is clamped to eps
  const double h = 0.5;
  const double norm = std::sqrt(2 * g * g + h * h);
  expect_near(out[0], {g / norm, g / norm, h / norm}, 1e-5);
  EXPECT_EQ(head.parameters().size(), 1u);  // p is learned
  config.learn_p = false;
  EXPECT_EQ(GemHead(3, config).parameters().size(), 0u);
}

TEST(Cls, IsTheNormalisedClsToken) {
  ClsHead head(2);
  BackboneTokens tokens;
  tokens.cls = torch::tensor({{3.0f, 4.0f}});
  expect_near(head.forward(tokens)[0], {0.6, 0.8}, 1e-6);
}

TEST(Whitening, DecorrelatesTrainingDescriptors) {
  torch::manual_seed(6);
  const auto mixing = torch::randn({6, 6});
  const auto x = torch::matmul(
      torch::randn({500, 6}) * torch::tensor({5.0f, 3.0f, 2.0f, 1.0f, 0.5f, 0.1f}), mixing);
  Whitening whitening;
  whitening.fit(x, 3);
  ASSERT_TRUE(whitening.fitted());
  EXPECT_EQ(whitening.output_dim(), 3);
  // Before the final L2, projected training data has identity covariance.
  const auto y = torch::matmul(x - whitening.mean(), whitening.projection());
  const auto covariance = torch::matmul(y.t(), y) / 499.0;
  EXPECT_TRUE(torch::allclose(covariance, torch::eye(3), 1e-3, 1e-3)) << covariance;
  const auto out = whitening.apply(x.slice(0, 0, 4));
  EXPECT_TRUE(torch::allclose(out.norm(2, 1), torch::ones({4}), 1e-5));
  Whitening too_few;
  try {
    too_few.fit(x.slice(0, 0, 3), 3);
    FAIL() << "no error";
  } catch (const lidarpr::Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("needs more than 3 training descriptors, got 3"));
  }
}

}  // namespace
