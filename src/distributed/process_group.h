#pragma once
/// \file
/// The collectives of data-parallel training, on LibTorch's own distributed engine (c10d):
/// a TCPStore rendezvous at MASTER_ADDR:MASTER_PORT, then ProcessGroupGloo for CPU tensors
/// or ProcessGroupNCCL for CUDA ones (in a CUDA LibTorch built with NCCL). Every collective
/// waits at most the group's timeout: a worker that died or hangs makes the others fail
/// with a lidarpr::Error naming this rank and the operation, never a silent hang. This
/// header is torch-free (tensors are only named).

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "distributed/backend.h"
#include "distributed/world.h"

namespace at {
class Tensor;
}

namespace lidarpr::distributed {

/// A collective in flight (ProcessGroup::start_all_reduce_sum): its tensors must not be
/// read or written until wait() returns. Dropping it unwaited leaves the collective to
/// finish on its own.
class PendingCollective {
 public:
  ~PendingCollective();
  PendingCollective(const PendingCollective&) = delete;
  PendingCollective& operator=(const PendingCollective&) = delete;
  /// Blocks until done; a peer gone or the group's timeout: lidarpr::Error naming the rank.
  void wait();

 private:
  friend class ProcessGroup;
  struct Impl;
  explicit PendingCollective(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

class ProcessGroup {
 public:
  /// Joins the world (rank 0 serves the store). `device` is model.device ("auto", "cpu",
  /// "cuda", "cuda:1"): auto picks NCCL when the model runs on CUDA. Throws lidarpr::Error
  /// when the port is taken, a peer does not arrive within `timeout`, or the backend is not
  /// in this LibTorch.
  static std::unique_ptr<ProcessGroup> connect(const WorldInfo& world, Backend backend,
                                               const std::string& device,
                                               std::chrono::milliseconds timeout);
  ~ProcessGroup();
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  int rank() const;
  int size() const;
  int local_rank() const;
  /// "gloo" or "nccl".
  std::string backend_name() const;

  /// Sums each tensor over the ranks, in place (contiguous tensors of one device).
  void all_reduce_sum(std::vector<at::Tensor>& tensors, const char* what);
  /// Starts the same sum and returns at once (Gloo works on its own threads, NCCL on its
  /// own stream), so that computation goes on while it runs.
  std::unique_ptr<PendingCollective> start_all_reduce_sum(std::vector<at::Tensor> tensors,
                                                          const char* what);
  /// Sums `count` host floats over the ranks, in place.
  void all_reduce_sum(float* values, std::size_t count, const char* what);
  /// Copies `root`'s tensors to every rank, in place.
  void broadcast(std::vector<at::Tensor>& tensors, int root, const char* what);
  /// True on every rank when `flag` is true on any rank (a stop request, an error).
  bool any(bool flag, const char* what);
  /// `root`'s text on every rank (through the store).
  std::string share_text(const std::string& text, int root, const std::string& key);
  /// Waits until every rank is here.
  void barrier(const char* what);

 private:
  friend class PendingCollective;
  struct Impl;
  explicit ProcessGroup(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Whether this LibTorch has the c10d engine (Debian's and the official builds do).
bool distributed_available();
/// Whether this build has c10d's Gloo backend (CPU collectives).
bool gloo_available();

/// The device of the rank with `local_rank` for model.device `device`: "auto" and "cuda"
/// become cuda:<local_rank> when CUDA is there (one GPU per local rank), else unchanged.
std::string rank_device(const std::string& device, int local_rank);

}  // namespace lidarpr::distributed
