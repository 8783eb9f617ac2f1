#include "recognition/model_scan_describer.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <chrono>

#include "core/checksum.h"
#include "core/elapsed.h"
#include "core/error.h"
#include "core/rng.h"
#include "model/place_model.h"
#include "projection/cache_file.h"
#include "projection/cache_key.h"
#include "projection/pipeline.h"

namespace lidarpr::recognition {
struct ModelScanDescriber::Impl {
  ModelDescriberOptions options;
  projection::ScanProjector projector;
  model::PlaceModel model;
  DescriberIdentity identity;
  bank::RerankData reranking;  ///< Column shift's kind, parameters and width; empty: off

  explicit Impl(const ModelDescriberOptions& o)
      : options(o),
        projector(o.preprocess, projection::only_enabled(o.projection, o.kind), o.sensor),
        model(o.model, o.seed) {}

  /// The image rounded as the cache stores it, so that online descriptors equal offline ones.
  void round_like_cache(projection::Image& image) const {
    projection::round_like_cache(options.tensor_dtype, image.data.data(), image.data.size());
  }

  /// Two describes of a blank image of the projection's size, so that the first scan does
  /// not pay TorchScript's profiling runs of a new graph and, in bf16 or int8, the first
  /// derivation of the reduced weights after the LoRA merge (ViT-B/16 int8: 724 ms on the
  /// first scan, 136 ms after; docs/benchmarks.md, loop). Does not change a descriptor.
  void warm_up() {
    const auto& spec = projector.projector(options.kind).spec();
    const auto blank =
        torch::zeros({1, static_cast<std::int64_t>(spec.channels.size()), spec.height, spec.width});
    for (int pass = 0; pass < 2; ++pass) model.describe(blank);
  }

  at::Tensor tensor_of(projection::Image& image) const {
    round_like_cache(image);
    return torch::from_blob(image.data.data(), {1, image.channels, image.height, image.width},
                            torch::kFloat32);
  }
};

ModelScanDescriber::ModelScanDescriber(const ModelDescriberOptions& options)
    : impl_(std::make_unique<Impl>(options)) {
  auto& m = *impl_;
  const auto& spec = m.projector.projector(options.kind).spec();
  if (static_cast<int>(spec.channels.size()) != options.model.input_channels) {
    fail(
        "the {} projection has {} channels but model.input_channels is {}: set one to match the "
        "other",
        projection::projection_name(options.kind), spec.channels.size(),
        options.model.input_channels);
  }
  m.identity.projection = projection::projection_name(options.kind);
  m.identity.projection_hash =
      projection::settings_hash(options.preprocess, options.projection, options.kind);
  m.identity.backbone_checksum = hex64(m.model.backbone_info().checksum);
  if (!options.checkpoint.empty()) {
    const auto file = model::checkpoint_file(options.checkpoint);
    m.model.load_checkpoint(file);
    model::require_trained_on(m.model, {m.identity.projection, m.identity.projection_hash}, file);
    if (m.model.head_needs_initialization()) {
      fail("checkpoint {} holds a NetVLAD head whose clusters were never initialised",
           file.string());
    }
    m.identity.checkpoint_checksum = hex64(checksum_file(file));
  }
  m.model.eval();
  if (!m.model.head_needs_initialization()) m.warm_up();
  m.identity.name = fmt::format("dinov3-{}-{}{}{}", m.model.head_kind(),
                                projection::projection_name(options.kind),
                                options.checkpoint.empty() ? "-untrained" : "",
                                model::precision_suffix(options.model.precision));
  m.identity.dimension = static_cast<std::size_t>(m.model.descriptor_dim());
  if (options.rerank.enabled) {
    m.reranking.kind = projection::rerank_kind(options.kind, "rerank.enabled");
    projection::check_rerank(*m.reranking.kind, options.rerank, "rerank");
    m.reranking.parameters = projection::rerank_parameters(*m.reranking.kind, options.rerank);
    m.reranking.width = projection::rerank_width(*m.reranking.kind, options.rerank,
                                                 static_cast<int>(spec.channels.size()));
  }
}

ModelScanDescriber::~ModelScanDescriber() = default;

const DescriberIdentity& ModelScanDescriber::identity() const {
  return impl_->identity;
}

bool ModelScanDescriber::head_needs_initialization() const {
  return impl_->model.head_needs_initialization();
}

std::vector<float> ModelScanDescriber::describe(const data::Scan& scan, StageTimes* times) {
  return describe_image(scan, times, nullptr);
}

std::vector<float> ModelScanDescriber::describe_image(const data::Scan& scan, StageTimes* times,
                                                      projection::Image* kept) {
  return describe_processed_image(preprocess(scan, times), times, kept);
}

projection::ProcessedScan ModelScanDescriber::preprocess(const data::Scan& scan,
                                                         StageTimes* times) {
  if (scan.empty()) fail("cannot describe an empty scan (no points)");
  const auto start = std::chrono::steady_clock::now();
  projection::ProcessedScan processed = impl_->projector.preprocess(scan);
  if (processed.size() == 0) {
    fail("no point of the scan's {} is left after preprocessing (ROI, ground removal)",
         scan.size());
  }
  if (times != nullptr) times->preprocess_ms += milliseconds_since(start);
  return processed;
}

std::string ModelScanDescriber::preprocessing_key() const {
  const auto& m = *impl_;
  return projection::canonical_text(m.options.preprocess) + "|" +
         projection::canonical_text(m.options.sensor) + "|curvature " +
         (m.projector.computes_curvature() ? "yes" : "no");
}

std::vector<float> ModelScanDescriber::describe_processed_image(
    const projection::ProcessedScan& processed, StageTimes* times, projection::Image* kept) {
  auto& m = *impl_;
  if (m.model.head_needs_initialization()) {
    fail(
        "the untrained NetVLAD head has no clusters yet: give a checkpoint, or call "
        "initialize_head() with a few scans first");
  }
  if (processed.size() == 0) fail("cannot describe a scan without points after preprocessing");
  auto start = std::chrono::steady_clock::now();
  auto images = m.projector.project(processed);
  if (times != nullptr) times->project_ms += milliseconds_since(start);
  start = std::chrono::steady_clock::now();
  auto& image = images.front();
  m.round_like_cache(image);
  std::vector<float> descriptor(m.identity.dimension);
  m.model.describe_into(image.data.data(), 1, image.channels, image.height, image.width,
                        descriptor.data(), /*l2_normalize=*/false);
  if (times != nullptr) times->describe_ms += milliseconds_since(start);
  if (kept != nullptr) *kept = std::move(image);
  return descriptor;
}

std::vector<float> ModelScanDescriber::signature_of(const projection::Image& image) const {
  // The image as the cache stores it: the row a bank exported with the same settings holds.
  return projection::rerank_signature(*impl_->reranking.kind, impl_->options.rerank,
                                      image.data.data(), image.channels, image.height, image.width);
}

std::vector<float> ModelScanDescriber::describe_preprocessed(const projection::ProcessedScan& scan,
                                                             StageTimes* times,
                                                             std::vector<float>& row) {
  row.clear();
  if (impl_->reranking.empty()) return describe_processed_image(scan, times, nullptr);
  projection::Image image;
  auto descriptor = describe_processed_image(scan, times, &image);
  row = signature_of(image);
  return descriptor;
}

bank::RerankData ModelScanDescriber::reranking() const {
  return impl_->reranking;
}

std::vector<float> ModelScanDescriber::describe_with_row(const data::Scan& scan, StageTimes* times,
                                                         std::vector<float>& row) {
  row.clear();
  if (impl_->reranking.empty()) return describe(scan, times);
  projection::Image image;
  auto descriptor = describe_image(scan, times, &image);
  row = signature_of(image);
  return descriptor;
}

PlaceComparison ModelScanDescriber::compare(const float* query_row,
                                            const float* candidate_row) const {
  const auto& m = *impl_;
  if (m.reranking.empty()) return ScanDescriber::compare(query_row, candidate_row);
  const int channels =
      projection::rerank_channels(*m.reranking.kind, m.options.rerank, m.reranking.width);
  const auto aligned = projection::align_rows(*m.reranking.kind, m.options.rerank, query_row,
                                              candidate_row, channels, m.options.kind);
  return {aligned.distance, aligned.yaw_deg};
}

void ModelScanDescriber::initialize_head(const std::vector<data::Scan>& scans) {
  auto& m = *impl_;
  if (!m.model.head_needs_initialization()) {
    fail("initialize_head: the {} head needs no initialisation (or already has its clusters)",
         m.model.head_kind());
  }
  if (scans.empty()) fail("initialize_head: no scans given");
  std::size_t next = 0;
  projection::Image image;
  m.model.initialize_head_from(
      [&]() -> at::Tensor {
        if (next == scans.size()) return {};
        image = std::move(m.projector.project(scans[next++]).front());
        return m.tensor_of(image);
      },
      Rng(m.options.seed).derive("recognition.head_init"));
  m.model.eval();
  m.warm_up();
  spdlog::info("untrained model: NetVLAD k-means on patch features of {} scans", scans.size());
}

}  // namespace lidarpr::recognition
