#include "distributed/process_group.h"

#include <fmt/format.h>
#include <torch/torch.h>

#include <chrono>
#include <cstring>
#include <thread>

#include "core/error.h"
#include "model/torch_compat.h"

#ifdef USE_DISTRIBUTED
#include <torch/csrc/distributed/c10d/ProcessGroup.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#ifdef USE_C10D_GLOO
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#endif
#ifdef USE_C10D_NCCL
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif
#endif

namespace lidarpr::distributed {

#ifdef USE_DISTRIBUTED

// What a backend object is. Up to 1.13 ProcessGroupGloo and ProcessGroupNCCL were
// ProcessGroups; since 2.0 they derive from c10d::Backend (a ProcessGroup now wraps
// backends), which carries the same allreduce / broadcast / barrier. Held directly, no
// wrapping ProcessGroup is needed for one backend per process.
#if LIDARPR_TORCH_AT_LEAST(2, 0)
using Collectives = c10d::Backend;
#else
using Collectives = c10d::ProcessGroup;
#endif

struct ProcessGroup::Impl {
  WorldInfo world;
  std::string backend;
  std::chrono::milliseconds timeout{};
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<Collectives> group;

  /// Runs a collective; c10d's errors (a peer gone, a timeout) become one clear line.
  template <typename Body>
  void run(const char* what, Body&& body) {
    try {
      body();
    } catch (const lidarpr::Error&) {
      throw;
    } catch (const std::exception& error) {
      fail(
          "rank {} of {}: {} failed within train.distributed.timeout_s = {} s (another worker "
          "died, hung or was interrupted): {}",
          world.rank, world.world_size, what, timeout.count() / 1000.0, first_line(error.what()));
    }
  }

  static std::string first_line(const std::string& text) { return text.substr(0, text.find('\n')); }
};

std::unique_ptr<ProcessGroup> ProcessGroup::connect(const WorldInfo& world, Backend backend,
                                                    const std::string& device,
                                                    std::chrono::milliseconds timeout) {
  const bool cuda =
      device.rfind("cuda", 0) == 0 || (device == "auto" && torch::cuda::is_available());
  auto impl = std::make_unique<Impl>();
  impl->world = world;
  impl->timeout = timeout;
  const bool nccl = backend == Backend::kNccl || (backend == Backend::kAuto && cuda);
  impl->backend = nccl ? "nccl" : "gloo";
  const auto start = std::chrono::steady_clock::now();
  const double timeout_s = static_cast<double>(timeout.count()) / 1000.0;
  require_resolvable_master(world);
  if (world.rank > 0) wait_for_rendezvous(world, timeout_s);
  try {
    c10d::TCPStoreOptions options;
    options.port = static_cast<std::uint16_t>(world.master_port);
    options.isServer = world.rank == 0;
    options.numWorkers = static_cast<std::size_t>(world.world_size);
    options.waitWorkers = false;  // counted below, against one deadline
    options.timeout = timeout;
    impl->store = c10::make_intrusive<c10d::TCPStore>(world.master_addr, options);
  } catch (const std::exception& error) {
    const std::string what = Impl::first_line(error.what());
    const bool port_taken = what.find("in use") != std::string::npos;
    fail("rank {} of {}: cannot {} the rendezvous at {}:{}{} ({}){}", world.rank, world.world_size,
         world.rank == 0 ? "serve" : "reach", world.master_addr, world.master_port,
         port_taken ? std::string() : fmt::format(" within {} s", timeout_s), what,
         port_taken ? " - MASTER_PORT is already in use: choose another" : "");
  }
  // Every rank counts itself in and waits for the others within timeout_s of starting:
  // a missing peer is named after the timeout, not after the store's and the backend's own
  // waits added up (twice the timeout and more).
  const auto deadline = start + timeout;
  std::int64_t joined = 0;
  impl->run("counting the workers at the rendezvous", [&] {
    joined = impl->store->add("lidarpr/joined", 1);
    while (joined < world.world_size) {
      if (std::chrono::steady_clock::now() >= deadline) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      joined = impl->store->add("lidarpr/joined", 0);
    }
  });
  if (joined < world.world_size) {
    fail(
        "rank {} of {}: {} of {} workers reached the rendezvous at {}:{} within "
        "train.distributed.timeout_s = {} s: the others did not start, died, or were given "
        "another MASTER_ADDR / MASTER_PORT",
        world.rank, world.world_size, joined, world.world_size, world.master_addr,
        world.master_port, timeout_s);
  }
  if (nccl) {
#ifdef USE_C10D_NCCL
    auto options = c10d::ProcessGroupNCCL::Options::create();
    options->timeout = timeout;
    impl->group = c10::make_intrusive<c10d::ProcessGroupNCCL>(impl->store, world.rank,
                                                              world.world_size, options);
#else
    fail(
        "train.distributed.backend {}: this LibTorch has no NCCL (a CPU build): use a CUDA "
        "LibTorch, or backend gloo",
        backend == Backend::kAuto ? "auto (CUDA device)" : "nccl");
#endif
  } else {
#ifdef USE_C10D_GLOO
    auto options = c10d::ProcessGroupGloo::Options::create(timeout);
    options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname(world.master_addr));
    impl->run("joining the Gloo group", [&] {
      impl->group = c10::make_intrusive<c10d::ProcessGroupGloo>(impl->store, world.rank,
                                                                world.world_size, options);
    });
#else
    fail(
        "train.distributed.backend gloo: this lidarpr has no Gloo (a LibTorch without it, or "
        "built with LIDARPR_WITH_GLOO=OFF): use a CUDA device and NCCL, or rebuild with Gloo");
#endif
  }
  return std::unique_ptr<ProcessGroup>(new ProcessGroup(std::move(impl)));
}

ProcessGroup::ProcessGroup(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ProcessGroup::~ProcessGroup() = default;

int ProcessGroup::rank() const {
  return impl_->world.rank;
}
int ProcessGroup::size() const {
  return impl_->world.world_size;
}
int ProcessGroup::local_rank() const {
  return impl_->world.local_rank;
}
std::string ProcessGroup::backend_name() const {
  return impl_->backend;
}

void ProcessGroup::all_reduce_sum(std::vector<at::Tensor>& tensors, const char* what) {
  if (tensors.empty()) return;
  start_all_reduce_sum(tensors, what)->wait();
}

struct PendingCollective::Impl {
  ProcessGroup::Impl* group = nullptr;
  const char* what = "";
  std::vector<at::Tensor> tensors;  ///< Kept alive while the collective runs
  c10::intrusive_ptr<c10d::Work> work;
};

PendingCollective::PendingCollective(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PendingCollective::~PendingCollective() = default;

void PendingCollective::wait() {
  if (!impl_->work) return;
  impl_->group->run(impl_->what, [&] { impl_->work->wait(impl_->group->timeout); });
  impl_->work.reset();
}

std::unique_ptr<PendingCollective> ProcessGroup::start_all_reduce_sum(
    std::vector<at::Tensor> tensors, const char* what) {
  auto pending = std::make_unique<PendingCollective::Impl>();
  pending->group = impl_.get();
  pending->what = what;
  pending->tensors = std::move(tensors);
  if (!pending->tensors.empty()) {
    impl_->run(what, [&] {
      c10d::AllreduceOptions options;
      options.reduceOp = c10d::ReduceOp::SUM;
      options.timeout = impl_->timeout;
      pending->work = impl_->group->allreduce(pending->tensors, options);
    });
  }
  return std::unique_ptr<PendingCollective>(new PendingCollective(std::move(pending)));
}

void ProcessGroup::all_reduce_sum(float* values, std::size_t count, const char* what) {
  std::vector<at::Tensor> tensors = {
      torch::from_blob(values, {static_cast<std::int64_t>(count)}, torch::kFloat32)};
  if (impl_->backend == "nccl") tensors[0] = tensors[0].cuda();
  all_reduce_sum(tensors, what);
  if (impl_->backend == "nccl") {
    std::memcpy(values, tensors[0].cpu().data_ptr<float>(), count * sizeof(float));
  }
}

void ProcessGroup::broadcast(std::vector<at::Tensor>& tensors, int root, const char* what) {
  impl_->run(what, [&] {
    for (auto& tensor : tensors) {
      std::vector<at::Tensor> one = {tensor};
      c10d::BroadcastOptions options;
      options.rootRank = root;
      options.timeout = impl_->timeout;
      impl_->group->broadcast(one, options)->wait(impl_->timeout);
    }
  });
}

bool ProcessGroup::any(bool flag, const char* what) {
  std::vector<at::Tensor> value = {torch::full({1}, flag ? 1.0f : 0.0f)};
  if (impl_->backend == "nccl") value[0] = value[0].cuda();
  all_reduce_sum(value, what);
  return value[0].item<float>() > 0.0f;
}

std::string ProcessGroup::share_text(const std::string& text, int root, const std::string& key) {
  std::string shared;
  impl_->run(key.c_str(), [&] {
    const std::string name = "lidarpr/" + key;
    if (rank() == root) {
      impl_->store->set(name, std::vector<std::uint8_t>(text.begin(), text.end()));
    }
    const auto bytes = impl_->store->get(name);
    shared.assign(bytes.begin(), bytes.end());
  });
  return shared;
}

void ProcessGroup::barrier(const char* what) {
  // A one-element all-reduce: Gloo's barrier takes no timeout in 1.13.
  any(false, what);
}

bool distributed_available() {
  return true;
}

bool gloo_available() {
#ifdef USE_C10D_GLOO
  return true;
#else
  return false;
#endif
}

#else  // LibTorch without c10d

struct ProcessGroup::Impl {};

std::unique_ptr<ProcessGroup> ProcessGroup::connect(const WorldInfo& world, Backend,
                                                    const std::string&, std::chrono::milliseconds) {
  fail("WORLD_SIZE={}: this LibTorch was built without torch.distributed (c10d)", world.world_size);
}
ProcessGroup::ProcessGroup(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ProcessGroup::~ProcessGroup() = default;
int ProcessGroup::rank() const {
  return 0;
}
int ProcessGroup::size() const {
  return 1;
}
int ProcessGroup::local_rank() const {
  return 0;
}
std::string ProcessGroup::backend_name() const {
  return "";
}
void ProcessGroup::all_reduce_sum(std::vector<at::Tensor>&, const char*) {}
void ProcessGroup::all_reduce_sum(float*, std::size_t, const char*) {}
struct PendingCollective::Impl {};
PendingCollective::PendingCollective(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PendingCollective::~PendingCollective() = default;
void PendingCollective::wait() {}
std::unique_ptr<PendingCollective> ProcessGroup::start_all_reduce_sum(std::vector<at::Tensor>,
                                                                      const char*) {
  return std::unique_ptr<PendingCollective>(
      new PendingCollective(std::make_unique<PendingCollective::Impl>()));
}
void ProcessGroup::broadcast(std::vector<at::Tensor>&, int, const char*) {}
bool ProcessGroup::any(bool flag, const char*) {
  return flag;
}
std::string ProcessGroup::share_text(const std::string& text, int, const std::string&) {
  return text;
}
void ProcessGroup::barrier(const char*) {}
bool distributed_available() {
  return false;
}
bool gloo_available() {
  return false;
}

#endif

std::string rank_device(const std::string& device, int local_rank) {
  const bool cuda = device == "cuda" || (device == "auto" && torch::cuda::is_available());
  return cuda ? fmt::format("cuda:{}", local_rank) : device;
}

}  // namespace lidarpr::distributed
