#include "core/threads.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/parallel_for.h"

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

TEST(ParallelFor, EveryItemRunsOnceOnAnyThreadCount) {
  for (const unsigned threads : {1u, 2u, 3u, 8u}) {
    std::vector<std::atomic<int>> runs(1000);
    std::mutex mutex;
    std::set<std::thread::id> ids;
    parallel_for(runs.size(), threads, [&](std::size_t i) {
      ++runs[i];
      std::lock_guard<std::mutex> lock(mutex);
      ids.insert(std::this_thread::get_id());
    });
    for (const auto& r : runs) ASSERT_EQ(r.load(), 1) << threads << " threads";
    EXPECT_LE(ids.size(), threads);
  }
  parallel_for(0, 4, [](std::size_t) { FAIL() << "no item to run"; });
}

TEST(ParallelFor, TheFirstErrorStopsTheRestAndIsRethrown) {
  std::atomic<std::size_t> ran{0};
  try {
    parallel_for(100000, 2, [&](std::size_t i) {
      ++ran;
      if (i == 10) throw std::runtime_error("item 10 failed");
      std::this_thread::sleep_for(std::chrono::microseconds(50));  // 5 s for all without a stop
    });
    FAIL() << "the error was swallowed";
  } catch (const std::runtime_error& error) {
    EXPECT_STREQ(error.what(), "item 10 failed");
  }
  EXPECT_LT(ran.load(), 1000u);  // the others stopped taking items
}

}  // namespace
}  // namespace lidarpr
