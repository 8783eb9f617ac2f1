// GradientBuckets on a real two-rank Gloo group: two threads of this process, each its own
// rank, each with its own parameters and gradients, as two workers would have them.
#include "train/gradient_buckets.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <chrono>
#include <memory>
#include <thread>

#include "distributed/process_group.h"
#include "distributed/world.h"
#include "support/test_support.h"

namespace lidarpr::train {
namespace {

// Sizes in the trainer's order; the buckets are filled from the back.
const std::vector<std::int64_t> kSizes = {12, 10, 4, 7, 1};

/// What a rank's micro-batch contributes to parameter i: exact small integers, so the sums
/// below compare exactly.
at::Tensor contribution(int rank, int micro, std::size_t i) {
  return torch::arange(kSizes[i], torch::kFloat32) +
         static_cast<float>(100 * rank + 10 * micro + i);
}

struct RankResult {
  std::vector<at::Tensor> gradients;
  std::size_t buckets = 0;
  std::size_t started_in_backward = 0;
};

/// One rank: two micro-batches (the second armed); parameter 0 (in the last bucket) is
/// outside the loss of the armed backward, and on rank 0 outside both.
RankResult run_rank(int rank, int port) {
  distributed::WorldInfo world;
  world.rank = rank;
  world.world_size = 2;
  world.local_rank = rank;
  world.master_addr = "127.0.0.1";
  world.master_port = port;
  auto group = distributed::ProcessGroup::connect(world, distributed::Backend::kGloo, "cpu",
                                                  std::chrono::seconds(30));
  std::vector<at::Tensor> parameters;
  for (const auto n : kSizes) parameters.push_back(torch::zeros({n}).requires_grad_(true));
  // 64 bytes: 16 floats a bucket, from the back: {1, 7, 4} = 12, then {10}, then {12}.
  GradientBuckets buckets(parameters, 64, *group);
  for (int micro = 0; micro < 2; ++micro) {
    if (micro == 1) buckets.arm();
    at::Tensor loss = torch::zeros({});
    for (std::size_t i = 0; i < parameters.size(); ++i) {
      const bool reached = i != 0 || (rank == 1 && micro == 0);
      if (reached) loss = loss + (parameters[i] * contribution(rank, micro, i)).sum();
    }
    loss.backward();
  }
  buckets.finish();
  RankResult result;
  for (const auto& p : parameters) result.gradients.push_back(p.grad().clone());
  result.buckets = buckets.bucket_count();
  result.started_in_backward = buckets.buckets_started_in_backward();
  return result;
}

TEST(GradientBuckets, TwoRanksEndWithTheSumOfBothRanksAccumulatedGradients) {
  if (!distributed::gloo_available()) LIDARPR_SKIP() << "this build has no Gloo";
  const int port = distributed::free_local_port();
  RankResult results[2];
  std::thread other([&] { results[1] = run_rank(1, port); });
  results[0] = run_rank(0, port);
  other.join();
  for (std::size_t i = 0; i < kSizes.size(); ++i) {
    at::Tensor expected = torch::zeros({kSizes[i]});
    for (int rank = 0; rank < 2; ++rank) {
      for (int micro = 0; micro < 2; ++micro) {
        const bool reached = i != 0 || (rank == 1 && micro == 0);
        if (reached) expected += contribution(rank, micro, i);
      }
    }
    for (int rank = 0; rank < 2; ++rank) {
      EXPECT_TRUE(torch::equal(results[rank].gradients[i], expected))
          << "parameter " << i << " on rank " << rank;
    }
  }
  for (const auto& result : results) {
    EXPECT_EQ(result.buckets, 3u);
    // The bucket holding parameter 0 waits for finish(): its gradient never arrives in the
    // armed backward; the two before it start inside it.
    EXPECT_EQ(result.started_in_backward, 2u);
  }
}

}  // namespace
}  // namespace lidarpr::train
