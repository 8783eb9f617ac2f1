#pragma once
/// \file
/// Who this process is in a data-parallel run, by torchrun's conventions: RANK,
/// WORLD_SIZE, LOCAL_RANK, MASTER_ADDR and MASTER_PORT in the environment, so that torchrun,
/// Slurm or Kubernetes can start lidarpr workers, and `lidarpr train --nproc-per-node N`
/// starts them itself. Torch-free.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

namespace lidarpr::distributed {

struct WorldInfo {
  int rank = 0;
  int world_size = 1;
  int local_rank = 0;
  std::string master_addr = "127.0.0.1";
  int master_port = 0;
  /// A launcher started this process with a rendezvous (torchrun's MASTER_ADDR and
  /// MASTER_PORT), even for one worker: it then joins a group of one, as PyTorch's DDP
  /// does (the baseline of a multi-GPU run: the same collectives on one GPU).
  bool launched = false;

  bool distributed() const { return world_size > 1 || launched; }
};

/// Reads a variable of the environment; absent = nullopt (tests pass their own).
using Environment = std::function<std::optional<std::string>(const std::string& name)>;

/// The process's environment.
Environment process_environment();

/// The world this process belongs to: without WORLD_SIZE (or with WORLD_SIZE=1 and no
/// MASTER_ADDR / MASTER_PORT) a single process; WORLD_SIZE=1 with both (torchrun
/// --nproc-per-node 1) a group of one; otherwise RANK, MASTER_ADDR and MASTER_PORT are
/// required (LOCAL_RANK defaults to RANK). Throws lidarpr::Error naming the variable and
/// what was expected.
WorldInfo world_from_environment(const Environment& environment = process_environment());

/// Throws lidarpr::Error naming MASTER_ADDR when `world.master_addr` does not resolve to an
/// address (checked before the rendezvous, whose own error would not say so).
void require_resolvable_master(const WorldInfo& world);

/// A worker of rank > 0: waits until something accepts TCP connections at MASTER_ADDR:
/// MASTER_PORT, trying every 100 ms, and throws lidarpr::Error after `timeout_s` seconds
/// (c10d's own connect retries back off exponentially and overshoot the timeout twofold).
void wait_for_rendezvous(const WorldInfo& world, double timeout_s);

/// A TCP port on 127.0.0.1 that is free now (bound and released), for a standalone
/// rendezvous of local workers.
int free_local_port();

}  // namespace lidarpr::distributed
