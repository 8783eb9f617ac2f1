#include "distributed/world.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <thread>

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

namespace {

/// The addresses of MASTER_ADDR:MASTER_PORT, or an error naming MASTER_ADDR.
std::unique_ptr<addrinfo, void (*)(addrinfo*)> resolve_master(const WorldInfo& world) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const int status = ::getaddrinfo(world.master_addr.c_str(),
                                   std::to_string(world.master_port).c_str(), &hints, &found);
  if (status != 0 || found == nullptr) {
    fail(
        "rank {} of {}: MASTER_ADDR '{}' does not resolve to an address ({}): set it to the "
        "host name or IP of rank 0",
        world.rank, world.world_size, world.master_addr, ::gai_strerror(status));
  }
  return {found, ::freeaddrinfo};
}

bool accepts_connections(const addrinfo* addresses) {
  for (const addrinfo* a = addresses; a != nullptr; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype, a->ai_protocol);
    if (fd < 0) continue;
    const bool connected = ::connect(fd, a->ai_addr, a->ai_addrlen) == 0;
    ::close(fd);
    if (connected) return true;
  }
  return false;
}

}  // namespace

void require_resolvable_master(const WorldInfo& world) {
  resolve_master(world);
}

void wait_for_rendezvous(const WorldInfo& world, double timeout_s) {
  const auto addresses = resolve_master(world);
  const auto start = std::chrono::steady_clock::now();
  const auto deadline = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                    std::chrono::duration<double>(timeout_s));
  while (!accepts_connections(addresses.get())) {
    if (std::chrono::steady_clock::now() >= deadline) {
      fail(
          "rank {} of {}: nothing accepted connections at MASTER_ADDR:MASTER_PORT {}:{} within "
          "train.distributed.timeout_s = {} s: rank 0 did not start, or died, or listens "
          "elsewhere",
          world.rank, world.world_size, world.master_addr, world.master_port, timeout_s);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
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
