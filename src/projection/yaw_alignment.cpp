#include "projection/yaw_alignment.h"

#include "core/error.h"

namespace lidarpr::projection {
namespace {

constexpr RerankKind kColumnShift = RerankKind::kColumnShift;
constexpr RerankKind kBevRotation = RerankKind::kBevRotation;

void require_known(RerankKind kind) {
  if (kind != kColumnShift && kind != kBevRotation) {
    const auto& names = bank::rerank_kind_names();
    fail("re-ranking kind '{}' is not an image layout's (expected {} or {})", names.name(kind),
         names.name(kColumnShift), names.name(kBevRotation));
  }
}

}  // namespace

ColumnAlignmentConfig RerankConfig::columns() const {
  return {sectors, bands};
}
BevRotationConfig RerankConfig::bev() const {
  return {cells, rotations};
}

RerankKind rerank_kind(ProjectionKind kind, const char* key) {
  if (kind == ProjectionKind::kBev) return kBevRotation;
  require_azimuth_columns(kind, key);
  return kColumnShift;
}

std::vector<std::pair<std::string, double>> rerank_parameters(RerankKind kind,
                                                              const RerankConfig& c) {
  require_known(kind);
  if (kind == kColumnShift) {
    return {{"sectors", c.sectors}, {"bands", c.bands}, {"candidates", c.candidates}};
  }
  return {{"cells", c.cells}, {"rotations", c.rotations}, {"candidates", c.candidates}};
}

void check_rerank(RerankKind kind, const RerankConfig& c, const char* key) {
  require_known(kind);
  if (c.candidates < 1) fail("{}.candidates: got {}, expected >= 1", key, c.candidates);
  if (kind == kColumnShift) {
    check_column_alignment(c.columns(), key);
  } else {
    check_bev_rotation(c.bev(), key);
  }
}

RerankConfig rerank_config(RerankKind kind,
                           const std::function<double(const std::string&)>& parameter,
                           const char* what) {
  require_known(kind);
  RerankConfig c;
  c.candidates = static_cast<int>(parameter("candidates"));
  if (kind == kColumnShift) {
    c.sectors = static_cast<int>(parameter("sectors"));
    c.bands = static_cast<int>(parameter("bands"));
  } else {
    c.cells = static_cast<int>(parameter("cells"));
    c.rotations = static_cast<int>(parameter("rotations"));
  }
  check_rerank(kind, c, what);
  return c;
}

std::size_t rerank_width(RerankKind kind, const RerankConfig& config, int channels) {
  require_known(kind);
  return kind == kColumnShift ? column_signature_size(config.columns(), channels)
                              : bev_signature_size(config.bev(), channels);
}

int rerank_channels(RerankKind kind, const RerankConfig& config, std::size_t width) {
  const std::size_t per_channel = rerank_width(kind, config, 1);
  if (width == 0 || width % per_channel != 0) {
    fail("{} re-ranking rows of width {}, expected a multiple of {} (one channel's)",
         bank::rerank_kind_names().name(kind), width, per_channel);
  }
  return static_cast<int>(width / per_channel);
}

std::vector<float> rerank_signature(RerankKind kind, const RerankConfig& config, const float* image,
                                    int channels, int height, int width) {
  require_known(kind);
  return kind == kColumnShift ? column_signature(image, channels, height, width, config.columns())
                              : bev_signature(image, channels, height, width, config.bev());
}

float aligned_distance(RerankKind kind, const RerankConfig& config, const float* query,
                       const float* candidate, int channels) {
  require_known(kind);
  return kind == kBevRotation
             ? align_bev(query, candidate, config.bev(), channels).distance
             : align_columns(query, candidate, config.columns(), channels).distance;
}

YawAlignment align_rows(RerankKind kind, const RerankConfig& config, const float* query,
                        const float* candidate, int channels, ProjectionKind projection) {
  require_known(kind);
  if (kind == kBevRotation) {
    const auto a = align_bev(query, candidate, config.bev(), channels);
    return {a.distance, a.yaw_deg};
  }
  const auto a = align_columns(query, candidate, config.columns(), channels);
  return {a.distance, shift_to_yaw_deg(a.shift, config.columns(), projection)};
}

}  // namespace lidarpr::projection
