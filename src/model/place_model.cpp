#include "model/place_model.h"

#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <algorithm>
#include <cstring>

#include "core/error.h"
#include "model/autocast_scope.h"
#include "model/compute_threads.h"
#include "model/device.h"
#include "model/place_model_impl.h"
#include "model/tensor_text.h"

namespace lidarpr::model {

PlaceModel::Impl::Impl(const ModelConfig& cfg, std::uint64_t seed)
    : config(cfg), rng(Rng(seed).derive("model")), device(resolve_device(cfg.device)) {
  if (config.input_channels <= 0)
    fail("model.input_channels is {}, expected >= 1", config.input_channels);
  if (config.batch_size <= 0) fail("model.batch_size is {}, expected >= 1", config.batch_size);
  if (config.threads != 0) set_compute_threads(config.threads, config.precision);
  backbone = with_context("loading model.backbone",
                          [&] { return std::make_unique<Backbone>(config.backbone, device); });
  const auto& info = backbone->info();
  if (config.lora.enabled) {
    lora = std::make_unique<LoraAdapters>(backbone->module(), config.lora, rng.derive("lora"));
  }
  with_context(fmt::format("model.precision {}", precision_names().name(config.precision)),
               [&] { backbone->set_inference_precision(config.precision); });
  HeadInput head_input{info.embed_dim, 0, 0};
  if (config.image_height > 0 && config.image_width > 0) {
    head_input.grid_rows = config.image_height / info.patch_size;
    head_input.grid_cols = config.image_width / info.patch_size;
  }
  head = with_context(fmt::format("building the {} head", head_type_names().name(config.head.type)),
                      [&] { return make_head(config.head, head_input, rng.derive("head")); });
  head->to(device);
  if (config.input_channels != 1 && config.input_channels != 3) {
    // Starts as the channel average replicated to RGB, so an untrained adapter passes
    // the projection's mean intensity on; trained with the head.
    auto conv = torch::nn::Conv2d(torch::nn::Conv2dOptions(config.input_channels, 3, 1));
    {
      torch::NoGradGuard no_grad;
      conv->weight.fill_(1.0 / config.input_channels);
      conv->bias.zero_();
    }
    conv->to(device);
    adapter = conv;
  }
  auto options = torch::TensorOptions().dtype(torch::kFloat32);
  mean = torch::tensor(std::vector<float>(info.mean.begin(), info.mean.end()), options)
             .view({1, 3, 1, 1})
             .to(device);
  std = torch::tensor(std::vector<float>(info.std.begin(), info.std.end()), options)
            .view({1, 3, 1, 1})
            .to(device);
  head->train(false);
  if (adapter) (*adapter)->train(false);
}

at::Tensor PlaceModel::Impl::prepare(const at::Tensor& images) {
  const std::int64_t p = backbone->info().patch_size;
  if (!images.defined() || images.dim() != 4) {
    fail("model input must be [B, C, H, W], got {}", shape_text(images));
  }
  if (images.size(0) == 0) fail("model input is an empty batch {}", shape_text(images));
  if (images.size(1) != config.input_channels) {
    fail("model.input_channels is {} but the images have {} channels (shape {})",
         config.input_channels, images.size(1), shape_text(images));
  }
  const std::int64_t h = images.size(2);
  const std::int64_t w = images.size(3);
  if (h < p || w < p || h % p != 0 || w % p != 0) {
    fail(
        "image size {}x{} is not a multiple of the backbone's patch size {} (shape {}); the "
        "projection's height and width must be multiples of {}",
        h, w, p, shape_text(images), p);
  }
  auto x = images.to(device, torch::kFloat32);
  if (config.input_channels == 1) {
    x = x.expand({-1, 3, -1, -1});
  } else if (adapter) {
    x = (*adapter)->forward(x);
  }
  return (x - mean) / std;
}

BackboneTokens PlaceModel::Impl::tokens(const at::Tensor& images) {
  const auto x = prepare(images);
  if (lora) lora->apply(training);
  return backbone->forward(x);
}

at::Tensor PlaceModel::Impl::descriptors_of(const BackboneTokens& tokens) {
  auto descriptors = head->forward(tokens);
  if (whitening.fitted()) descriptors = whitening.apply(descriptors);
  return descriptors;
}

PlaceModel::PlaceModel(const ModelConfig& config, std::uint64_t seed)
    : impl_(std::make_unique<Impl>(config, seed)) {
  const auto counts = parameter_counts();
  spdlog::info("model: backbone {} ({}, C {}, {:.2f}M frozen parameters) on {}; head {} ({}-D)",
               impl_->backbone->info().path.string(), impl_->backbone->info().arch,
               impl_->backbone->info().embed_dim, counts.backbone / 1e6, impl_->device.str(),
               impl_->head->kind(), impl_->head->output_dim());
  if (impl_->lora) {
    spdlog::info(
        "model: LoRA r {} alpha {} on {} layers: {:.3f}M trainable parameters adapt {:.2f}M "
        "weights",
        config.lora.rank, config.lora.alpha, impl_->lora->target_names().size(), counts.lora / 1e6,
        counts.lora_adapted / 1e6);
  }
  spdlog::info("model: {:.3f}M trainable parameters in all (LoRA {}, head {}, adapter {})",
               counts.trainable() / 1e6, counts.lora, counts.head, counts.adapter);
}

PlaceModel::~PlaceModel() = default;
PlaceModel::PlaceModel(PlaceModel&&) noexcept = default;
PlaceModel& PlaceModel::operator=(PlaceModel&&) noexcept = default;

const ModelInput& PlaceModel::input() const {
  return impl_->input;
}

void PlaceModel::set_input(const ModelInput& input) {
  impl_->input = input;
}

const ModelConfig& PlaceModel::config() const {
  return impl_->config;
}
const BackboneInfo& PlaceModel::backbone_info() const {
  return impl_->backbone->info();
}
c10::Device PlaceModel::device() const {
  return impl_->device;
}
Backbone& PlaceModel::backbone() {
  return *impl_->backbone;
}
Head& PlaceModel::head() {
  return *impl_->head;
}
LoraAdapters* PlaceModel::lora() {
  return impl_->lora.get();
}
std::string PlaceModel::head_kind() const {
  return impl_->head->kind();
}
bool PlaceModel::is_training() const {
  return impl_->training;
}
bool PlaceModel::whitening_fitted() const {
  return impl_->whitening.fitted();
}
bool PlaceModel::head_needs_initialization() const {
  return impl_->head->needs_initialization();
}

std::int64_t PlaceModel::descriptor_dim() const {
  return impl_->whitening.fitted() ? impl_->whitening.output_dim() : impl_->head->output_dim();
}

ParameterCounts PlaceModel::parameter_counts() const {
  ParameterCounts counts;
  counts.backbone = impl_->backbone->info().parameter_count;
  if (impl_->lora) {
    counts.lora = impl_->lora->parameter_count();
    counts.lora_adapted = impl_->lora->adapted_weight_count();
  }
  for (const auto& p : impl_->head->parameters()) counts.head += p.numel();
  if (impl_->adapter) {
    for (const auto& p : (*impl_->adapter)->parameters()) counts.adapter += p.numel();
  }
  return counts;
}

std::vector<at::Tensor> PlaceModel::lora_parameters() const {
  return impl_->lora ? impl_->lora->parameters() : std::vector<at::Tensor>{};
}

std::vector<at::Tensor> PlaceModel::head_parameters() const {
  auto out = impl_->head->parameters();
  if (impl_->adapter) {
    for (const auto& p : (*impl_->adapter)->parameters()) out.push_back(p);
  }
  return out;
}

void PlaceModel::train(bool on) {
  impl_->training = on;
  impl_->head->train(on);
  if (impl_->adapter) (*impl_->adapter)->train(on);
  if (on && impl_->lora) impl_->lora->unmerge();
}

std::vector<std::size_t> evenly_spread(std::size_t total, std::size_t count) {
  count = std::min(total, count);
  std::vector<std::size_t> chosen;
  for (std::size_t i = 0; i < count; ++i) chosen.push_back(i * total / count);
  return chosen;
}

at::Tensor PlaceModel::forward(const at::Tensor& images) {
  return impl_->descriptors_of(impl_->tokens(images));
}

at::Tensor PlaceModel::describe(const at::Tensor& images) {
  const bool was_training = impl_->training;
  if (was_training) train(false);
  torch::NoGradGuard no_grad;
  if (impl_->lora) impl_->lora->merge();
  std::vector<at::Tensor> parts;
  const std::int64_t total = images.dim() > 0 ? images.size(0) : 0;
  if (images.dim() != 4 || total == 0) impl_->prepare(images);  // reports the bad shape
  // model.autocast is CUDA's mixed precision of a float32 backbone; a reduced precision
  // brings its own (model/reduced_precision.h).
  const bool autocast = impl_->config.autocast && impl_->device.is_cuda() &&
                        impl_->config.precision == Precision::kFloat32;
  for (std::int64_t start = 0; start < total; start += impl_->config.batch_size) {
    const auto batch = images.slice(0, start, std::min(total, start + impl_->config.batch_size));
    AutocastScope scope(autocast, impl_->config.autocast_dtype);
    const auto tokens = impl_->backbone->infer(impl_->prepare(batch));
    parts.push_back(impl_->descriptors_of(tokens).to(torch::kCPU, torch::kFloat32));
  }
  if (was_training) train(true);
  return torch::cat(parts, 0);
}

void PlaceModel::describe_into(const float* pixels, std::int64_t count, std::int64_t channels,
                               std::int64_t height, std::int64_t width, float* out,
                               bool l2_normalize) {
  if (count == 0) return;
  // from_blob wants a mutable pointer; the images are only read.
  const auto images = torch::from_blob(const_cast<float*>(pixels), {count, channels, height, width},
                                       torch::kFloat32);
  auto descriptors = describe(images);
  if (l2_normalize) {
    descriptors = torch::nn::functional::normalize(
        descriptors, torch::nn::functional::NormalizeFuncOptions().dim(1).eps(1e-12));
  }
  descriptors = descriptors.contiguous();
  LIDARPR_CHECK(descriptors.dim() == 2 && descriptors.size(0) == count &&
                    descriptors.size(1) == descriptor_dim(),
                "PlaceModel::describe returned shape {} for {} images of D = {}",
                shape_text(descriptors), count, descriptor_dim());
  std::memcpy(out, descriptors.data_ptr<float>(),
              static_cast<std::size_t>(descriptors.numel()) * sizeof(float));
}

BackboneTokens PlaceModel::features(const at::Tensor& images) {
  torch::NoGradGuard no_grad;
  const bool was_training = impl_->training;
  impl_->training = false;  // no LoRA dropout
  auto tokens = impl_->tokens(images);
  impl_->training = was_training;
  return tokens;
}

at::Tensor PlaceModel::sample_patch_features(const at::Tensor& images, Rng& rng) {
  const auto map = features(images).patch_map.to(torch::kCPU, torch::kFloat32);  // [B, C, h, w]
  const std::int64_t b = map.size(0);
  const std::int64_t positions = map.size(2) * map.size(3);
  const std::int64_t per_image =
      std::min<std::int64_t>(impl_->config.head.netvlad.kmeans_samples_per_image, positions);
  const auto flat = map.flatten(2);  // [B, C, hw]
  std::vector<at::Tensor> samples;
  std::vector<std::int64_t> order(static_cast<std::size_t>(positions));
  for (std::int64_t i = 0; i < b; ++i) {
    for (std::int64_t j = 0; j < positions; ++j) order[static_cast<std::size_t>(j)] = j;
    rng.shuffle(order);
    const auto index = torch::tensor(
        std::vector<std::int64_t>(order.begin(), order.begin() + per_image), torch::kLong);
    samples.push_back(flat[i].index_select(1, index).t());  // [S, C]
  }
  return torch::cat(samples, 0).contiguous();
}

void PlaceModel::initialize_head(const at::Tensor& local_features) {
  auto* netvlad = dynamic_cast<NetVladHead*>(impl_->head.get());
  if (netvlad == nullptr) {
    fail("model.head.type '{}' needs no initialisation from features (only netvlad does)",
         impl_->head->kind());
  }
  Rng kmeans_rng = impl_->rng.derive("kmeans");
  netvlad->initialize(local_features, impl_->config.head.netvlad.kmeans_iterations, kmeans_rng);
  spdlog::info("model: NetVLAD initialised by k-means ({} clusters, {} features, alpha {:.3g})",
               impl_->config.head.netvlad.clusters, local_features.size(0), netvlad->alpha());
}

void PlaceModel::initialize_head_from(const std::function<at::Tensor()>& next_images, Rng rng) {
  std::vector<at::Tensor> features;
  for (at::Tensor images = next_images(); images.defined(); images = next_images()) {
    features.push_back(sample_patch_features(images, rng));
  }
  if (features.empty()) fail("NetVLAD initialisation: no images to take patch features from");
  initialize_head(torch::cat(features, 0));
}

void PlaceModel::fit_whitening(const at::Tensor& descriptors) {
  const int dim = impl_->config.head.whitening_dim;
  if (dim <= 0)
    fail("model.head.whitening_dim is 0: set it to the whitened dimension to fit whitening");
  if (descriptors.dim() != 2 || descriptors.size(1) != impl_->head->output_dim()) {
    fail("whitening is fitted on head descriptors [N, {}], got {}", impl_->head->output_dim(),
         shape_text(descriptors));
  }
  impl_->whitening.fit(descriptors, dim);
  impl_->whitening.to(impl_->device);
  spdlog::info("model: PCA-whitening {} -> {} fitted on {} descriptors", descriptors.size(1), dim,
               descriptors.size(0));
}

}  // namespace lidarpr::model
