#include "distributed/world.h"

#include <arpa/inet.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <map>
#include <thread>

#include "core/error.h"
#include "distributed/launcher.h"

namespace lidarpr::distributed {
namespace {

using ::testing::HasSubstr;

Environment fake(std::map<std::string, std::string> values) {
  return [values](const std::string& name) -> std::optional<std::string> {
    const auto it = values.find(name);
    if (it == values.end()) return std::nullopt;
    return it->second;
  };
}

TEST(World, TorchrunVariablesGiveTheRank) {
  const WorldInfo single = world_from_environment(fake({}));
  EXPECT_FALSE(single.distributed());
  EXPECT_FALSE(world_from_environment(fake({{"WORLD_SIZE", "1"}})).distributed());
  // torchrun --nproc-per-node 1: a group of one, as DDP makes.
  const WorldInfo one = world_from_environment(fake({{"WORLD_SIZE", "1"},
                                                     {"RANK", "0"},
                                                     {"MASTER_ADDR", "127.0.0.1"},
                                                     {"MASTER_PORT", "29500"}}));
  EXPECT_TRUE(one.distributed());
  EXPECT_EQ(one.world_size, 1);
  EXPECT_EQ(one.master_port, 29500);
  const WorldInfo world = world_from_environment(fake(
      {{"WORLD_SIZE", "4"}, {"RANK", "3"}, {"MASTER_ADDR", "node0"}, {"MASTER_PORT", "29500"}}));
  EXPECT_TRUE(world.distributed());
  EXPECT_EQ(world.rank, 3);
  EXPECT_EQ(world.local_rank, 3);  // LOCAL_RANK defaults to RANK
  EXPECT_EQ(world.world_size, 4);
  EXPECT_EQ(world.master_addr, "node0");
  EXPECT_EQ(world.master_port, 29500);
  EXPECT_EQ(world_from_environment(fake({{"WORLD_SIZE", "4"},
                                         {"RANK", "3"},
                                         {"LOCAL_RANK", "1"},
                                         {"MASTER_ADDR", "node0"},
                                         {"MASTER_PORT", "29500"}}))
                .local_rank,
            1);
}

TEST(World, MalformedVariablesNameTheVariable) {
  auto expect_error = [](std::map<std::string, std::string> values, const std::string& message) {
    try {
      world_from_environment(fake(std::move(values)));
      FAIL() << "expected an error";
    } catch (const Error& error) {
      EXPECT_THAT(error.what(), HasSubstr(message));
    }
  };
  expect_error({{"WORLD_SIZE", "two"}}, "WORLD_SIZE='two': expected a whole number in [1, 65536]");
  expect_error({{"WORLD_SIZE", "2"}}, "WORLD_SIZE=2 but RANK is not set");
  expect_error({{"WORLD_SIZE", "2"}, {"RANK", "0"}, {"MASTER_ADDR", "h"}},
               "WORLD_SIZE=2 but MASTER_PORT is not set");
  expect_error({{"WORLD_SIZE", "2"}, {"RANK", "0"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "0"}},
               "MASTER_PORT='0': expected a whole number in [1, 65535]");
  expect_error({{"WORLD_SIZE", "2"}, {"RANK", "1x"}}, "RANK='1x'");
}

TEST(World, FreePortsAreUsablePorts) {
  const int port = free_local_port();
  EXPECT_GT(port, 0);
  EXPECT_LE(port, 65535);
}

TEST(World, AnUnresolvableMasterAddressIsNamed) {
  WorldInfo world;
  world.rank = 1;
  world.world_size = 2;
  world.master_addr = "no-such-host.invalid";
  world.master_port = 29500;
  try {
    require_resolvable_master(world);
    FAIL() << "no-such-host.invalid resolved";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("rank 1 of 2: MASTER_ADDR 'no-such-host.invalid' does not "
                                        "resolve to an address"));
  }
}

TEST(World, AMissingRankZeroFailsAfterTheTimeoutAndNotLater) {
  WorldInfo world;
  world.rank = 1;
  world.world_size = 2;
  world.master_port = free_local_port();  // nothing listens there
  const auto start = std::chrono::steady_clock::now();
  try {
    wait_for_rendezvous(world, 0.5);
    FAIL() << "nothing listens, yet the rendezvous was reached";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("within train.distributed.timeout_s = 0.5 s"));
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(seconds, 0.5);
  EXPECT_LT(seconds, 2.0);
}

TEST(World, TheRendezvousIsReachedOnceRankZeroListens) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)), 0);
  ASSERT_EQ(::listen(fd, 4), 0);
  socklen_t length = sizeof(address);
  ASSERT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length), 0);
  WorldInfo world;
  world.rank = 1;
  world.world_size = 2;
  world.master_port = ntohs(address.sin_port);
  wait_for_rendezvous(world, 5.0);
  ::close(fd);
}

/// Not a test of its own: the body of the workers that Launcher.TheSummaryTellsTheFailure
/// starts (this binary, filtered to this case, with LIDARPR_LAUNCHER_TEST_WORKER set): rank 1
/// fails with 3, rank 0 waits to be stopped. Run by ctest directly, it returns at once.
TEST(LauncherWorker, ActsAsARankWhenLaunched) {
  if (std::getenv("LIDARPR_LAUNCHER_TEST_WORKER") == nullptr) return;
  const char* rank = std::getenv("RANK");
  if (rank != nullptr && std::string(rank) == "1") std::_Exit(3);
  std::this_thread::sleep_for(std::chrono::seconds(60));
  std::_Exit(0);
}

TEST(Launcher, TheSummaryTellsTheFailureFromTheStopItCaused) {
  ::setenv("LIDARPR_LAUNCHER_TEST_WORKER", "1", 1);
  const auto start = std::chrono::steady_clock::now();
  const LaunchResult result =
      launch_local_workers(2, {"--gtest_filter=LauncherWorker.ActsAsARankWhenLaunched"}, 0.5);
  ::unsetenv("LIDARPR_LAUNCHER_TEST_WORKER");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 30.0);
  EXPECT_EQ(result.exit_code, 3);
  ASSERT_EQ(result.workers.size(), 2u);
  EXPECT_TRUE(result.workers[0].stopped_by_launcher);
  EXPECT_FALSE(result.workers[1].stopped_by_launcher);
  EXPECT_THAT(result.summary, HasSubstr("rank 0 was stopped by the launcher after another rank "
                                        "failed"));
  EXPECT_THAT(result.summary, HasSubstr("rank 1 exited with 3"));
  EXPECT_THAT(result.summary, ::testing::Not(HasSubstr("killed by signal 9")));
}

TEST(Launcher, TheWorkersCommandLineDropsTheLaunchOption) {
  EXPECT_EQ(without_option({"train", "c.yaml", "--nproc-per-node", "2", "--set", "a=1"},
                           "--nproc-per-node"),
            (std::vector<std::string>{"train", "c.yaml", "--set", "a=1"}));
  EXPECT_EQ(without_option({"train", "--nproc-per-node=4", "c.yaml"}, "--nproc-per-node"),
            (std::vector<std::string>{"train", "c.yaml"}));
}

}  // namespace
}  // namespace lidarpr::distributed
