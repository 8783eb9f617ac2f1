#include "model/torch_compat.h"

#include <gtest/gtest.h>

#include "model/autocast_scope.h"

namespace lidarpr {
namespace {

// The version test every LibTorch difference in model/torch_compat.h branches on.
TEST(TorchCompat, VersionTestComparesMajorThenMinor) {
  constexpr int major = TORCH_VERSION_MAJOR, minor = TORCH_VERSION_MINOR;
  EXPECT_TRUE(LIDARPR_TORCH_AT_LEAST(major, minor));
  EXPECT_TRUE(LIDARPR_TORCH_AT_LEAST(major, 0));
  EXPECT_TRUE(LIDARPR_TORCH_AT_LEAST(major - 1, 99));
  EXPECT_FALSE(LIDARPR_TORCH_AT_LEAST(major, minor + 1));
  EXPECT_FALSE(LIDARPR_TORCH_AT_LEAST(major + 1, 0));
}

// Switching CUDA autocast on and off is legal on a CPU-only build too (it sets the
// thread's dispatch state; only CUDA kernels read it), so the scope's calls run here.
TEST(TorchCompat, CudaAutocastSwitchesWithoutCuda) {
  ASSERT_FALSE(torch_compat::cuda_autocast_enabled());
  torch_compat::set_cuda_autocast(true);
  EXPECT_TRUE(torch_compat::cuda_autocast_enabled());
  torch_compat::set_cuda_autocast(false);
  EXPECT_FALSE(torch_compat::cuda_autocast_enabled());
  const at::ScalarType before = torch_compat::cuda_autocast_dtype();
  {
    const model::AutocastScope on(true, model::AutocastType::kBFloat16);
    EXPECT_TRUE(torch_compat::cuda_autocast_enabled());
    EXPECT_EQ(torch_compat::cuda_autocast_dtype(), at::kBFloat16);
  }
  EXPECT_FALSE(torch_compat::cuda_autocast_enabled());
  EXPECT_EQ(torch_compat::cuda_autocast_dtype(), before);
  {
    const model::AutocastScope on(true, model::AutocastType::kFloat16);
    EXPECT_EQ(torch_compat::cuda_autocast_dtype(), at::kHalf);
  }
  const model::AutocastScope off(false, model::AutocastType::kBFloat16);
  EXPECT_FALSE(torch_compat::cuda_autocast_enabled());
  EXPECT_EQ(torch_compat::cuda_autocast_dtype(), before);
}

}  // namespace
}  // namespace lidarpr
