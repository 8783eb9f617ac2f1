#include "describe/sequence_describer.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "core/checksum.h"
#include "core/error.h"
#include "core/rng.h"
#include "data/open_sequence.h"
#include "describe/model_describer.h"
#include "model/place_model.h"
#include "projection/cache_builder.h"
#include "projection/cache_key.h"
#include "projection/sequence_source.h"
#include "projection/yaw_alignment.h"

namespace lidarpr::describe {
namespace fs = std::filesystem;

std::string projection_hash(const DescribeSettings& settings, projection::ProjectionKind kind) {
  return projection::settings_hash(settings.preprocess, settings.projection, kind);
}

struct SequenceDescriber::Impl {
  DescribeSettings settings;  // a copy: the describer may outlive the caller's settings
  DescribeOptions options;
  projection::ProjectionKind kind;
  model::PlaceModel model;
  std::string checksum;
  std::string model_hash;     ///< bank::BankMeta::model_hash of every bank this describer writes
  std::string init_sequence;  ///< Untrained NetVLAD: k-means source (empty: not chosen yet)
  bank::DescribeShare share;  ///< This process's part of a data-parallel export

  Impl(const DescribeSettings& c, DescribeOptions o)
      : settings(c),
        options(std::move(o)),
        kind(projection::parse_projection(options.projection.empty() ? settings.model_projection
                                                                     : options.projection)),
        model(settings.model, settings.seed),
        model_hash(hex64(checksum64(settings.model_keys +
                                    "backbone: " + hex64(model.backbone_info().checksum) + "\n"))),
        init_sequence(options.head_init_sequence) {}

  /// Identity of a bank of `sequence` made by this describer (its rows aside).
  bank::BankMeta bank_meta(const std::string& describer, const std::string& sequence) const {
    bank::BankMeta meta;
    meta.describer = describer;
    meta.checkpoint_checksum = checksum;
    meta.projection_hash = projection_hash(settings, kind);
    meta.projection = projection::projection_name(kind);
    meta.backbone_checksum = hex64(model.backbone_info().checksum);
    meta.model_hash = model_hash;
    meta.dataset = data::format_name(settings.dataset.format);
    meta.sequence = sequence;
    return meta;
  }

  /// NetVLAD of the untrained model: k-means over patch features of `cache`'s frames.
  void initialize_head(const projection::ProjectionCache& cache, const std::string& sequence_id) {
    const auto chosen = model::evenly_spread(
        cache.size(), static_cast<std::size_t>(std::max(1, settings.head_init_frames)));
    spdlog::info("untrained model: NetVLAD k-means on patch features of {} frames of {}",
                 chosen.size(), sequence_id);
    const auto shape = cache.shape();
    const std::size_t batch = static_cast<std::size_t>(std::max(1, settings.model.batch_size));
    std::vector<float> pixels;
    std::size_t start = 0;
    model.initialize_head_from(
        [&]() -> at::Tensor {
          if (start >= chosen.size()) return {};
          const std::size_t count = std::min(batch, chosen.size() - start);
          pixels.resize(count * cache.values_per_frame());
          for (std::size_t b = 0; b < count; ++b) {
            cache.read(chosen[start + b], pixels.data() + b * cache.values_per_frame());
          }
          start += count;
          return torch::from_blob(pixels.data(),
                                  {static_cast<std::int64_t>(count), shape[0], shape[1], shape[2]},
                                  torch::kFloat32);
        },
        Rng(settings.seed).derive("describe.head_init"));
  }
};

SequenceDescriber::SequenceDescriber(const DescribeSettings& settings, DescribeOptions options) {
  const fs::path checkpoint =
      options.checkpoint.empty() ? fs::path() : model::checkpoint_file(options.checkpoint);
  impl_ = std::make_unique<Impl>(settings, std::move(options));
  if (!checkpoint.empty()) {
    impl_->model.load_checkpoint(checkpoint);
    model::require_trained_on(
        impl_->model,
        {projection::projection_name(impl_->kind), projection_hash(impl_->settings, impl_->kind)},
        checkpoint);
    if (impl_->model.head_needs_initialization()) {
      fail(
          "checkpoint {} holds a NetVLAD head whose clusters were never initialised (not written "
          "by "
          "`lidarpr train`): it cannot describe frames",
          checkpoint.string());
    }
    impl_->checksum = hex64(checksum_file(checkpoint));
    spdlog::info("model: checkpoint {} ({})", checkpoint.string(), impl_->checksum);
  }
  impl_->model.eval();
}

SequenceDescriber::~SequenceDescriber() = default;

std::string SequenceDescriber::describer_name() const {
  std::string name = fmt::format("dinov3-{}-{}", impl_->model.head_kind(),
                                 projection::projection_name(impl_->kind));
  if (impl_->options.checkpoint.empty()) {
    name += "-untrained";
    if (impl_->model.head_kind() == "netvlad" && !impl_->init_sequence.empty()) {
      std::string folder = impl_->init_sequence;
      std::replace(folder.begin(), folder.end(), '/', '-');
      name += "-kmeans-" + folder;
    }
  }
  return name + model::precision_suffix(impl_->model.config().precision);
}

projection::ProjectionKind SequenceDescriber::projection() const {
  return impl_->kind;
}

const std::string& SequenceDescriber::checkpoint_checksum() const {
  return impl_->checksum;
}

namespace {

/// The re-ranking `settings` ask for (projection/yaw_alignment.h), its kind and parameters
/// (no values); empty when rerank.enabled is off.
bank::RerankData rerank_of(const DescribeSettings& settings, projection::ProjectionKind kind) {
  bank::RerankData data;
  if (!settings.rerank.enabled) return data;
  data.kind = projection::rerank_kind(kind, "rerank.enabled");
  projection::check_rerank(*data.kind, settings.rerank, "rerank");
  data.parameters = projection::rerank_parameters(*data.kind, settings.rerank);
  return data;
}

/// Each frame's signature from its cached tensor.
void add_signatures(bank::RerankData& data, const projection::ProjectionCache& cache,
                    const projection::RerankConfig& config) {
  const auto [channels, height, width] = cache.shape();
  data.width = projection::rerank_width(*data.kind, config, channels);
  data.values.reserve(cache.size() * data.width);
  std::vector<float> tensor;
  for (std::size_t i = 0; i < cache.size(); ++i) {
    tensor = cache.read(i);
    const auto signature =
        with_context(fmt::format("cache {} frame {}", cache.path().string(), i), [&] {
          return projection::rerank_signature(*data.kind, config, tensor.data(), channels, height,
                                              width);
        });
    data.values.insert(data.values.end(), signature.begin(), signature.end());
  }
}

}  // namespace

bank::DescriptorBank SequenceDescriber::frames_of(const std::string& name, Purpose purpose) const {
  const DescribeSettings& settings = impl_->settings;
  bank::DescriptorBank bank = frames_bank(*open_for_description(settings, name, purpose));
  bank.meta = impl_->bank_meta(describer_name(), name);
  bank.rerank = rerank_of(settings, impl_->kind);
  bank.meta.normalized = settings.eval.normalize;
  return bank;
}

bank::DescriptorBank SequenceDescriber::describe(const std::string& name, Purpose purpose) {
  const DescribeSettings& settings = impl_->settings;
  const auto sequence = open_for_description(settings, name, purpose);
  const auto source = projection::frame_source(*sequence);
  const projection::CacheSettings cache_settings{
      settings.preprocess, projection::only_enabled(settings.projection, impl_->kind),
      settings.cache};
  const auto report = projection::build_cache(source, cache_settings, settings.output.progress);
  spdlog::info("{} {} cache: {} frames, {} computed, {} reused", sequence->id(),
               projection::projection_name(impl_->kind), report.frames, report.computed,
               report.reused);
  const auto cache = projection::open_cache(source, cache_settings, impl_->kind);
  LIDARPR_CHECK(cache.size() == sequence->size(), "cache {} holds {} frames, sequence {} has {}",
                cache.path().string(), cache.size(), sequence->id(), sequence->size());
  check_channels(impl_->model, cache);  // before the k-means, which would fail less clearly

  if (impl_->model.head_needs_initialization()) {
    if (impl_->init_sequence.empty() || impl_->init_sequence == name) {
      impl_->init_sequence = name;
      impl_->initialize_head(cache, sequence->id());
    } else {
      const auto init = open_for_description(settings, impl_->init_sequence, Purpose::kExport);
      const auto init_source = projection::frame_source(*init);
      projection::build_cache(init_source, cache_settings, settings.output.progress);
      impl_->initialize_head(projection::open_cache(init_source, cache_settings, impl_->kind),
                             init->id());
    }
  }

  bank::DescriptorBank frames = frames_bank(*sequence);
  bank::BankMeta meta = impl_->bank_meta(describer_name(), name);

  bank::RerankData rerank = rerank_of(settings, impl_->kind);  // refused before describing
  ModelDescriber describer(impl_->model, cache, meta.describer);
  bank::DescriptorBank bank = bank::describe_bank(
      describer, std::move(frames.poses), std::move(frames.timestamps), std::move(frames.frame_ids),
      std::move(meta), static_cast<std::size_t>(std::max(1, settings.eval.batch_size)),
      settings.eval.normalize, settings.output.progress, impl_->share);
  if (!rerank.empty()) {
    add_signatures(rerank, cache, settings.rerank);
    bank.rerank = std::move(rerank);
  }
  return bank;
}

void SequenceDescriber::share_work(bank::DescribeShare share) {
  impl_->share = std::move(share);
}

}  // namespace lidarpr::describe
