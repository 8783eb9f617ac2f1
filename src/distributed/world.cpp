#include "distributed/world.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "core/error.h"

namespace lidarpr::distributed {
namespace {

/// A whole decimal number in [low, high], or an error naming the variable.
int integer_variable(const std::string& name, const std::string& text, int low, int high) {
  std::size_t used = 0;
  long value = 0;
  try {
    value = std::stol(text, &used, 10);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || value < low || value > high) {
    fail("environment variable {}='{}': expected a whole number in [{}, {}]", name, text, low,
         high);
  }
  return static_cast<int>(value);
}

}  // namespace

Environment process_environment() {
  return [](const std::string& name) -> std::optional<std::string> {
    const char* value = std::getenv(name.c_str());
    if (value == nullptr) return std::nullopt;
    return std::string(value);
  };
}

WorldInfo world_from_environment(const Environment& environment) {
  WorldInfo world;
  const auto size = environment("WORLD_SIZE");
  if (!size) return world;
  world.world_size = integer_variable("WORLD_SIZE", *size, 1, 65536);
  if (world.world_size == 1 && (!environment("MASTER_ADDR") || !environment("MASTER_PORT"))) {
    return world;
  }
  world.launched = true;
  auto required = [&](const char* name) {
    const auto value = environment(name);
    if (!value || value->empty()) {
      fail(
          "WORLD_SIZE={} but {} is not set: a data-parallel worker needs RANK, MASTER_ADDR and "
          "MASTER_PORT (torchrun's variables), or start the workers with `lidarpr train "
          "--nproc-per-node N`",
          world.world_size, name);
    }
    return *value;
  };
  world.rank = integer_variable("RANK", required("RANK"), 0, world.world_size - 1);
  const auto local = environment("LOCAL_RANK");
  world.local_rank =
      local ? integer_variable("LOCAL_RANK", *local, 0, world.world_size - 1) : world.rank;
  world.master_addr = required("MASTER_ADDR");
  world.master_port = integer_variable("MASTER_PORT", required("MASTER_PORT"), 1, 65535);
  return world;
}

int free_local_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) fail("cannot open a socket to find a free port: {}", std::strerror(errno));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  socklen_t length = sizeof(address);
  const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0 &&
                  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0;
  const int error = errno;
  ::close(fd);
  if (!ok) fail("cannot find a free port on 127.0.0.1: {}", std::strerror(error));
  return ntohs(address.sin_port);
}

}  // namespace lidarpr::distributed
