#include "train/pretrainer.h"

#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/rng.h"
#include "model/backbone.h"
#include "model/place_model.h"
#include "train/gradient_norm.h"
#include "train/info_nce.h"
#include "train/schedule.h"
#include "train/tensor_yaw.h"
#include "train/tuples.h"

namespace lidarpr::train {
namespace {

model::ModelConfig without_lora(model::ModelConfig config) {
  config.lora.enabled = false;  // every weight trains: adapters would add nothing
  return config;
}

/// Positives only: a pretraining step's negatives are the other pairs' images.
TupleConfig anchors_need_one_negative(TupleConfig tuples) {
  tuples.negatives = 1;
  return tuples;
}

}  // namespace

struct Pretrainer::Impl {
  PretrainerSettings settings;
  model::PlaceModel model;
  std::vector<PretrainPool> pools;
  std::vector<TupleSampler> samplers;
  std::vector<at::Tensor> weights;  ///< Backbone and head parameters, all trained
  std::unique_ptr<torch::optim::AdamW> optimizer;
  Rng rng;

  Impl(const PretrainerSettings& s, std::vector<PretrainPool> p)
      : settings(s),
        model(without_lora(s.model), s.seed),
        pools(std::move(p)),
        rng(Rng(s.seed).derive("pretrain")) {}

  /// Images `frames` of pool `pool`: [N, C, H, W] float32 on the CPU, each turned by a
  /// random yaw drawn from `turns` when given (pretrain.augment_rotation), else as stored.
  at::Tensor images(std::size_t pool, const std::vector<std::size_t>& frames,
                    Rng* turns = nullptr) const {
    const auto& source = *pools[pool].images;
    const auto shape = source.shape();
    const TensorYaw yaw = turns != nullptr ? pools[pool].yaw : TensorYaw::kNone;
    auto batch = torch::empty(
        {static_cast<std::int64_t>(frames.size()), shape.channels, shape.height, shape.width},
        torch::kFloat32);
    float* out = batch.data_ptr<float>();
    std::vector<float> stored(yaw == TensorYaw::kNone ? 0 : shape.elements());
    for (std::size_t i = 0; i < frames.size(); ++i) {
      float* image = out + i * shape.elements();
      if (yaw == TensorYaw::kNone) {
        source.read(frames[i], 0.0, image);
      } else {
        source.read(frames[i], 0.0, stored.data());
        turn_image(stored.data(), shape, yaw, random_turn(yaw, shape, *turns), image);
      }
    }
    return batch;
  }

  /// One step on pool `pool` (`step` counts from 1): loss and accuracy. Throws
  /// lidarpr::Error naming the step, before the weights change, when the loss or a
  /// gradient is not finite.
  std::pair<double, double> step(std::size_t pool, std::int64_t step_number, Rng& draw) {
    const auto& sampler = samplers[pool];
    std::vector<std::size_t> anchors = sampler.anchors();
    draw.shuffle(anchors);
    const std::size_t pairs = std::min<std::size_t>(
        static_cast<std::size_t>(settings.pretrain.batch_pairs), anchors.size());
    anchors.resize(pairs);
    std::vector<std::size_t> frames = anchors;
    for (const std::size_t anchor : anchors)
      frames.push_back(sampler.random_positive(anchor, draw));

    // Candidates closer than the negative distance to an anchor (its other positives, or
    // frames between the thresholds) are neither positives nor negatives: left out.
    const auto n = static_cast<std::int64_t>(pairs);
    auto ambiguous = torch::zeros({n, n}, torch::kBool);
    auto* flag = ambiguous.data_ptr<bool>();
    for (std::size_t i = 0; i < pairs; ++i) {
      for (std::size_t j = 0; j < pairs; ++j) {
        if (i != j && !sampler.is_negative(frames[i], frames[pairs + j]))
          flag[i * pairs + j] = true;
      }
    }

    model.train(true);
    // Anchor and positive turn independently: the pair teaches invariance to the yaw.
    Rng turns = draw.derive("yaw");
    const auto batch = images(pool, frames, settings.pretrain.augment_rotation ? &turns : nullptr);
    const auto descriptors = model.forward(batch);  // rows of unit length
    const auto result = info_nce(descriptors.slice(0, 0, n), descriptors.slice(0, n, 2 * n),
                                 ambiguous, settings.pretrain.temperature);
    optimizer->zero_grad();
    result.loss.backward();
    const at::Tensor host = torch::stack({result.loss.detach().to(torch::kFloat64),
                                          squared_gradient_norm(weights, result.loss.options())})
                                .cpu();
    const double loss = host[0].item<double>(), gradient_norm2 = host[1].item<double>();
    if (!std::isfinite(loss) || !std::isfinite(gradient_norm2)) {
      fail(
          "pretraining diverged at step {} (pool {}): the {} is {}; nothing was written (lower "
          "pretrain.lr or set pretrain.grad_clip_norm)",
          step_number, pools[pool].name, std::isfinite(loss) ? "gradient's squared norm" : "loss",
          std::isfinite(loss) ? gradient_norm2 : loss);
    }
    if (settings.pretrain.grad_clip_norm > 0.0) {
      torch::nn::utils::clip_grad_norm_(weights, settings.pretrain.grad_clip_norm);
    }
    optimizer->step();
    return {loss, result.accuracy};
  }
};

Pretrainer::Pretrainer(const PretrainerSettings& settings, std::vector<PretrainPool> pools)
    : impl_(std::make_unique<Impl>(settings, std::move(pools))) {
  auto& impl = *impl_;
  if (impl.model.head_needs_initialization()) {
    fail(
        "pretraining cannot use model.head.type '{}': it needs k-means on features a backbone "
        "being trained does not have yet; pretrain with mean_std, gem or cls (the head is "
        "not saved, the backbone is)",
        impl.model.head_kind());
  }
  if (impl.pools.empty()) fail("pretrain: no (world, projection) pool to train on");
  for (const auto& pool : impl.pools) {
    if (pool.images == nullptr) fail("pretrain pool {} has no images", pool.name);
    if (pool.images->size() != pool.frames.positions.size()) {
      fail("pretrain pool {}: {} images for {} frames", pool.name, pool.images->size(),
           pool.frames.positions.size());
    }
    if (pool.images->shape().channels != settings.model.input_channels) {
      fail("pretrain pool {}: its images have {} channels but model.input_channels is {}",
           pool.name, pool.images->shape().channels, settings.model.input_channels);
    }
    impl.samplers.push_back(with_context(fmt::format("pretrain pool {}", pool.name), [&] {
      return TupleSampler(pool.frames, anchors_need_one_negative(pool.tuples));
    }));
  }
  for (auto parameter : impl.model.backbone().module().parameters()) {
    parameter.requires_grad_(true);
    impl.weights.push_back(parameter);
  }
  for (const auto& parameter : impl.model.head_parameters()) impl.weights.push_back(parameter);
  impl.optimizer = std::make_unique<torch::optim::AdamW>(
      impl.weights, torch::optim::AdamWOptions(settings.pretrain.lr)
                        .weight_decay(settings.pretrain.weight_decay));
  spdlog::info("pretrain: {} weights trained ({:.3f}M), {} pools, {} steps of {} pairs",
               impl.weights.size(), static_cast<double>(trainable_parameters()) / 1e6,
               impl.pools.size(), settings.pretrain.steps, settings.pretrain.batch_pairs);
}

Pretrainer::~Pretrainer() = default;

PretrainSummary Pretrainer::run(const std::atomic<bool>& stop,
                                const std::function<void(const PretrainStep&)>& after_step) {
  auto& impl = *impl_;
  const auto& config = impl.settings.pretrain;
  PretrainSummary summary;
  const auto start = std::chrono::steady_clock::now();
  ProgressBar bar("pretrain", static_cast<std::uint64_t>(config.steps),
                  impl.settings.output.progress, impl.settings.output.progress_interval);
  for (std::int64_t s = 0; s < config.steps; ++s) {
    if (stop.load()) {
      summary.interrupted = true;
      break;
    }
    const auto step_start = std::chrono::steady_clock::now();
    PretrainStep record;
    record.step = s + 1;
    record.pool = static_cast<std::size_t>(s) % impl.pools.size();
    record.lr_factor = lr_factor(config.schedule, s, config.steps, 0);
    for (auto& group : impl.optimizer->param_groups()) {
      static_cast<torch::optim::AdamWOptions&>(group.options()).lr(config.lr * record.lr_factor);
    }
    Rng draw = impl.rng.derive(static_cast<std::uint64_t>(s));
    std::tie(record.loss, record.accuracy) = impl.step(record.pool, record.step, draw);
    record.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - step_start).count();
    summary.steps.push_back(record);
    bar.set_status(fmt::format("{} loss {:.3f} acc {:.2f}", impl.pools[record.pool].name,
                               record.loss, record.accuracy));
    bar.advance();
    if (after_step) after_step(record);
  }
  bar.finish();
  impl.model.eval();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

void Pretrainer::save_backbone(const std::filesystem::path& path,
                               const std::vector<std::pair<std::string, std::string>>& provenance) {
  auto& module = impl_->model.backbone().module();
  if (const auto bad = model::non_finite_parameters(module); !bad.empty()) {
    fail("refusing to write backbone {}: weight '{}' holds a non-finite value", path.string(),
         bad.front());
  }
  for (const auto& [name, text] : provenance) {
    if (module.hasattr(name)) {
      if (!module.attr(name).isString()) {
        fail("backbone attribute '{}' exists and is not a string: cannot record provenance in it",
             name);
      }
      module.setattr(name, text);
    } else {
      module.register_attribute(name, c10::StringType::get(), text);
    }
  }
  std::ostringstream bytes;
  module.save(bytes);
  if (!path.parent_path().empty()) std::filesystem::create_directories(path.parent_path());
  atomic_write_file(path, bytes.str());
}

std::vector<float> Pretrainer::describe(std::size_t pool, const std::vector<std::size_t>& frames) {
  LIDARPR_CHECK(pool < impl_->pools.size(), "pool {} of {}", pool, impl_->pools.size());
  const auto descriptors = impl_->model.describe(impl_->images(pool, frames)).contiguous();
  const float* data = descriptors.data_ptr<float>();
  return std::vector<float>(data, data + descriptors.numel());
}

std::int64_t Pretrainer::descriptor_dim() const {
  return impl_->model.descriptor_dim();
}

std::int64_t Pretrainer::trainable_parameters() const {
  std::int64_t count = 0;
  for (const auto& weight : impl_->weights) count += weight.numel();
  return count;
}

}  // namespace lidarpr::train
