#include "core/file_lock.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "support/test_support.h"

namespace lidarpr {
namespace {

// A second process that wants the lock waits until the holder lets go; a killed holder
// releases it (the kernel does).
TEST(FileLock, ASecondProcessWaitsForTheHolder) {
  testing::TempDir dir;
  const auto lock_path = dir / "build.lock";
  const auto order = dir / "order.txt";
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    {
      FileLock lock(lock_path, "child");
      std::ofstream(order, std::ios::app) << "child took it\n";
      std::this_thread::sleep_for(std::chrono::milliseconds(400));
      std::ofstream(order, std::ios::app) << "child let go\n";
    }
    ::_exit(0);
  }
  // Give the child time to take the lock first.
  for (int i = 0; i < 200 && !std::filesystem::exists(order); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  {
    FileLock lock(lock_path, "parent");
    std::ofstream(order, std::ios::app) << "parent took it\n";
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  std::ifstream in(order);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, "child took it\nchild let go\nparent took it\n");

  const pid_t killed = ::fork();
  ASSERT_GE(killed, 0);
  const auto held = dir / "held";
  if (killed == 0) {
    FileLock lock(lock_path, "killed");
    std::ofstream(held) << "held\n";
    ::pause();
  }
  for (int i = 0; i < 400 && !std::filesystem::exists(held); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(std::filesystem::exists(held));
  ::kill(killed, SIGKILL);
  ::waitpid(killed, &status, 0);
  const auto start = std::chrono::steady_clock::now();
  FileLock after(lock_path, "after a kill");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2));
}

}  // namespace
}  // namespace lidarpr
