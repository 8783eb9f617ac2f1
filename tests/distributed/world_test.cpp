#include "distributed/world.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>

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

TEST(Launcher, TheWorkersCommandLineDropsTheLaunchOption) {
  EXPECT_EQ(without_option({"train", "c.yaml", "--nproc-per-node", "2", "--set", "a=1"},
                           "--nproc-per-node"),
            (std::vector<std::string>{"train", "c.yaml", "--set", "a=1"}));
  EXPECT_EQ(without_option({"train", "--nproc-per-node=4", "c.yaml"}, "--nproc-per-node"),
            (std::vector<std::string>{"train", "c.yaml"}));
}

}  // namespace
}  // namespace lidarpr::distributed
