#include "core/threads.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <thread>

namespace lidarpr {
namespace {

TEST(WorkerCount, APositiveSettingIsTakenAndZeroMeansEveryHardwareThread) {
  EXPECT_EQ(worker_count(3), 3u);
  EXPECT_EQ(worker_count(1), 1u);
  const unsigned hardware = std::max(1u, std::thread::hardware_concurrency());
  EXPECT_EQ(worker_count(0), hardware);
  EXPECT_EQ(worker_count(-2), hardware);
  EXPECT_GE(worker_count(0), 1u);
}

}  // namespace
}  // namespace lidarpr
