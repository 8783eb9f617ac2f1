// SerialWorker: tasks run in order on one thread, a full queue refuses, the destructor runs
// what is queued.
#include "core/serial_worker.h"

#include <gtest/gtest.h>

#include <future>
#include <thread>
#include <vector>

namespace lidarpr {
namespace {

TEST(SerialWorker, RunsTasksInOrderOnOneThreadAndRefusesBeyondItsCapacity) {
  std::promise<void> release, started;
  std::shared_future<void> released = release.get_future().share();
  std::vector<int> order;  // written by the worker only
  std::vector<std::thread::id> threads;
  SerialWorker worker;
  ASSERT_TRUE(worker.try_submit(
      [&] {
        started.set_value();
        released.wait();
        order.push_back(0);
        threads.push_back(std::this_thread::get_id());
      },
      2));
  started.get_future().wait();  // task 0 runs: the queue is empty again
  EXPECT_EQ(worker.outstanding(), 1u);
  for (int k = 1; k <= 2; ++k) {
    EXPECT_TRUE(worker.try_submit(
        [&, k] {
          order.push_back(k);
          threads.push_back(std::this_thread::get_id());
        },
        2));
  }
  EXPECT_FALSE(worker.try_submit([&] { order.push_back(99); }, 2));  // two wait: full
  EXPECT_TRUE(worker.try_submit([&] { order.push_back(4); }, 3));    // a larger bound: room
  EXPECT_EQ(worker.outstanding(), 4u);                               // one running, three waiting
  EXPECT_FALSE(worker.on_worker_thread());
  release.set_value();
  worker.wait_idle();
  EXPECT_EQ(worker.outstanding(), 0u);
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 4}));
  ASSERT_EQ(threads.size(), 3u);
  EXPECT_NE(threads[0], std::this_thread::get_id());
  EXPECT_EQ(threads[0], threads[1]);
  EXPECT_EQ(threads[1], threads[2]);
  EXPECT_TRUE(worker.try_submit([&] { order.push_back(3); }, 1));  // room again
  worker.wait_idle();
  EXPECT_EQ(order.back(), 3);
}

TEST(SerialWorker, TheDestructorRunsWhatIsQueued) {
  std::vector<int> order;
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  {
    SerialWorker worker;
    worker.try_submit([&] { released.wait(); }, 4);
    for (int k = 0; k < 3; ++k) worker.try_submit([&, k] { order.push_back(k); }, 4);
    release.set_value();
  }
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2}));
}

}  // namespace
}  // namespace lidarpr
