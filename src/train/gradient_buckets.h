#pragma once
/// \file
/// Data-parallel gradient sums overlapped with the backward pass, as PyTorch's DDP does
/// them: the trainable parameters are split into buckets of about `bucket_bytes`, in the
/// reverse of their order (roughly the order backward produces their gradients); when the
/// last gradient of a bucket arrives (and the buckets before it have started: the order is
/// fixed, so every rank issues the same collectives in the same order), the bucket's
/// all-reduce starts on the process group's own threads (Gloo) or stream (NCCL) while
/// backward goes on with the earlier layers. finish() starts the buckets still waiting (a
/// parameter without a gradient this step counts as zeros), waits for all of them and
/// writes the sums into the gradients.
///
/// With gradient accumulation, only the step's last backward is armed: a hook then sums
/// the gradient arriving with the ones accumulated by the earlier micro-batches.

#include <cstddef>
#include <memory>
#include <vector>

namespace at {
class Tensor;
}
namespace lidarpr::distributed {
class ProcessGroup;
}

namespace lidarpr::train {

class GradientBuckets {
 public:
  /// Registers one gradient hook per parameter (removed by the destructor). The group must
  /// outlive this object.
  GradientBuckets(const std::vector<at::Tensor>& parameters, std::size_t bucket_bytes,
                  distributed::ProcessGroup& group);
  ~GradientBuckets();
  GradientBuckets(const GradientBuckets&) = delete;
  GradientBuckets& operator=(const GradientBuckets&) = delete;

  /// The next backward's gradients start the sums (call before the step's last backward).
  void arm();
  /// After that backward: starts what is left, waits, and sets every parameter's gradient
  /// to its sum over the ranks. Returns the seconds spent waiting for the collectives (the
  /// communication backward did not hide).
  double finish();

  std::size_t bucket_count() const;
  /// Buckets whose all-reduce started inside the last armed backward (the rest started in
  /// finish()).
  std::size_t buckets_started_in_backward() const;

 private:
  struct State;
  std::shared_ptr<State> state_;
};

}  // namespace lidarpr::train
