#include "describe/model_describer.h"

#include <utility>

#include "core/error.h"
#include "model/place_model.h"

namespace lidarpr::describe {

void check_channels(const model::PlaceModel& model, const projection::ProjectionCache& cache) {
  const int channels = cache.shape()[0];
  if (channels != model.config().input_channels) {
    fail(
        "{}: the cached projection has {} channels but model.input_channels is {} (set "
        "model.input_channels to {} or choose a projection with {} channels)",
        cache.path().string(), channels, model.config().input_channels, channels,
        model.config().input_channels);
  }
}

ModelDescriber::ModelDescriber(model::PlaceModel& model, const projection::ProjectionCache& cache,
                               std::string name)
    : model_(model), cache_(cache), name_(std::move(name)) {
  check_channels(model_, cache_);
  LIDARPR_CHECK(!model_.head_needs_initialization(),
                "ModelDescriber: the NetVLAD head of '{}' is not initialised", name_);
  dimension_ = static_cast<std::size_t>(model_.descriptor_dim());
}

void ModelDescriber::describe(const std::vector<std::size_t>& frames, float* out) {
  if (frames.empty()) return;
  const auto shape = cache_.shape();
  const std::size_t per_frame = cache_.values_per_frame();
  pixels_.resize(frames.size() * per_frame);
  for (std::size_t b = 0; b < frames.size(); ++b)
    cache_.read(frames[b], pixels_.data() + b * per_frame);
  model_.describe_into(pixels_.data(), static_cast<std::int64_t>(frames.size()), shape[0], shape[1],
                       shape[2], out, /*l2_normalize=*/false);
}

}  // namespace lidarpr::describe
