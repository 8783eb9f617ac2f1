#include "train/gradient_buckets.h"

#include <torch/torch.h>

#include <chrono>
#include <mutex>

#include "core/error.h"
#include "distributed/process_group.h"

namespace lidarpr::train {

struct GradientBuckets::State {
  struct Slot {
    at::Tensor parameter;
    std::size_t bucket = 0;
    std::int64_t offset = 0;  ///< In the bucket's flat buffer
    bool ready = false;       ///< Its gradient is in the buffer (this step)
  };
  struct Bucket {
    at::Tensor flat;
    std::vector<std::size_t> slots;
    std::size_t missing = 0;  ///< Gradients still to arrive this step
    std::unique_ptr<distributed::PendingCollective> pending;
    bool started_in_backward = false;
  };

  distributed::ProcessGroup* group = nullptr;
  std::vector<Slot> slots;
  std::vector<Bucket> buckets;
  std::vector<unsigned> hooks;  ///< Hook handle per slot
  std::mutex mutex;             ///< Hooks run on autograd's threads
  bool armed = false;
  /// Buckets start strictly in index order, each once its gradients are all there: every
  /// rank then issues the same collectives in the same order (c10d pairs them by order),
  /// whatever order backward delivers the gradients in.
  std::size_t next_to_start = 0;

  at::Tensor view_of(std::size_t s) {
    const Slot& slot = slots[s];
    return buckets[slot.bucket].flat.slice(0, slot.offset, slot.offset + slot.parameter.numel());
  }

  void start(Bucket& bucket, bool in_backward) {
    bucket.pending = group->start_all_reduce_sum({bucket.flat}, "summing gradients");
    bucket.started_in_backward = in_backward;
  }

  void on_gradient(std::size_t s, const at::Tensor& gradient) {
    const std::lock_guard<std::mutex> lock(mutex);
    if (!armed) return;
    Slot& slot = slots[s];
    LIDARPR_CHECK(!slot.ready, "a second gradient for parameter {} in one backward", s);
    // The hook runs before autograd accumulates `gradient` into .grad, which holds the
    // earlier micro-batches' share (or nothing).
    const at::Tensor& accumulated = slot.parameter.grad();
    torch::NoGradGuard no_grad;
    view_of(s).copy_(accumulated.defined() ? (accumulated + gradient).reshape({-1})
                                           : gradient.reshape({-1}));
    slot.ready = true;
    --buckets[slot.bucket].missing;
    while (next_to_start < buckets.size() && buckets[next_to_start].missing == 0) {
      start(buckets[next_to_start++], true);
    }
  }
};

GradientBuckets::GradientBuckets(const std::vector<at::Tensor>& parameters,
                                 std::size_t bucket_bytes, distributed::ProcessGroup& group)
    : state_(std::make_shared<State>()) {
  LIDARPR_CHECK(bucket_bytes > 0, "bucket size 0");
  State& state = *state_;
  state.group = &group;
  // Reverse order: the head's and the last layers' gradients come first in backward.
  std::size_t bucket_used = 0;
  std::vector<std::int64_t> sizes;
  for (auto p = parameters.rbegin(); p != parameters.rend(); ++p) {
    LIDARPR_CHECK(p->requires_grad() && p->is_leaf(), "a trainable parameter must be a leaf");
    const std::size_t bytes = static_cast<std::size_t>(p->numel()) * p->element_size();
    const bool fits =
        !state.buckets.empty() && bucket_used + bytes <= bucket_bytes &&
        state.slots[state.buckets.back().slots.front()].parameter.options().dtype() ==
            p->options().dtype() &&
        state.slots[state.buckets.back().slots.front()].parameter.device() == p->device();
    if (!fits) {
      state.buckets.emplace_back();
      sizes.push_back(0);
      bucket_used = 0;
    }
    State::Slot slot;
    slot.parameter = *p;
    slot.bucket = state.buckets.size() - 1;
    slot.offset = sizes.back();
    sizes.back() += p->numel();
    bucket_used += bytes;
    state.buckets.back().slots.push_back(state.slots.size());
    state.slots.push_back(std::move(slot));
  }
  for (std::size_t b = 0; b < state.buckets.size(); ++b) {
    const at::Tensor& first = state.slots[state.buckets[b].slots.front()].parameter;
    state.buckets[b].flat = torch::zeros({sizes[b]}, first.options().requires_grad(false));
  }
  // The hooks hold the state weakly: a parameter keeps its hooks alive, and the state keeps
  // the parameters, so a strong reference would be a cycle.
  const std::weak_ptr<State> weak = state_;
  for (std::size_t s = 0; s < state.slots.size(); ++s) {
    state.hooks.push_back(state.slots[s].parameter.register_hook([weak, s](const at::Tensor& g) {
      if (auto alive = weak.lock()) alive->on_gradient(s, g);
    }));
  }
}

GradientBuckets::~GradientBuckets() {
  for (std::size_t s = 0; s < state_->slots.size(); ++s) {
    state_->slots[s].parameter.remove_hook(state_->hooks[s]);
  }
}

void GradientBuckets::arm() {
  const std::lock_guard<std::mutex> lock(state_->mutex);
  for (auto& slot : state_->slots) slot.ready = false;
  for (auto& bucket : state_->buckets) {
    bucket.missing = bucket.slots.size();
    bucket.pending.reset();
    bucket.started_in_backward = false;
  }
  state_->next_to_start = 0;
  state_->armed = true;
}

double GradientBuckets::finish() {
  State& state = *state_;
  const std::lock_guard<std::mutex> lock(state.mutex);
  LIDARPR_CHECK(state.armed, "GradientBuckets::finish without arm");
  state.armed = false;
  torch::NoGradGuard no_grad;
  for (; state.next_to_start < state.buckets.size(); ++state.next_to_start) {
    auto& bucket = state.buckets[state.next_to_start];
    // Parameters the loss did not reach this step: their accumulated gradient, or zeros.
    for (const std::size_t s : bucket.slots) {
      if (state.slots[s].ready) continue;
      const at::Tensor& accumulated = state.slots[s].parameter.grad();
      if (accumulated.defined()) {
        state.view_of(s).copy_(accumulated.reshape({-1}));
      } else {
        state.view_of(s).zero_();
      }
    }
    state.start(bucket, false);
  }
  const auto wait_start = std::chrono::steady_clock::now();
  for (auto& bucket : state.buckets) bucket.pending->wait();
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wait_start).count();
  for (std::size_t s = 0; s < state.slots.size(); ++s) {
    at::Tensor& parameter = state.slots[s].parameter;
    const at::Tensor sum = state.view_of(s).view_as(parameter);
    if (parameter.grad().defined()) {
      parameter.mutable_grad().copy_(sum);
    } else {
      parameter.mutable_grad() = sum.clone();
    }
  }
  return waited;
}

std::size_t GradientBuckets::bucket_count() const {
  return state_->buckets.size();
}

std::size_t GradientBuckets::buckets_started_in_backward() const {
  const std::lock_guard<std::mutex> lock(state_->mutex);
  std::size_t count = 0;
  for (const auto& bucket : state_->buckets) count += bucket.started_in_backward ? 1 : 0;
  return count;
}

}  // namespace lidarpr::train
