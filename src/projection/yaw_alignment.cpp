#include "projection/yaw_alignment.h"

#include "core/error.h"

namespace lidarpr::projection {
namespace {

constexpr const char* kColumnShift = "column_shift";
constexpr const char* kBevRotation = "bev_rotation";

void require_known(const std::string& kind) {
  if (kind != kColumnShift && kind != kBevRotation) {
    fail("re-ranking kind '{}': expected {} or {}", kind, kColumnShift, kBevRotation);
  }
}

}  // namespace

std::string rerank_kind(ProjectionKind kind, const char* key) {
  if (kind == ProjectionKind::kBev) return kBevRotation;
  require_azimuth_columns(kind, key);
  return kColumnShift;
}

std::vector<std::pair<std::string, double>> rerank_parameters(const std::string& kind,
                                                              const RerankConfig& c) {
  require_known(kind);
  if (kind == kColumnShift) {
    return {{"sectors", c.sectors}, {"bands", c.bands}, {"candidates", c.candidates}};
  }
  return {{"cells", c.cells}, {"rotations", c.rotations}, {"candidates", c.candidates}};
}

void check_rerank(const std::string& kind, const RerankConfig& c, const char* key) {
  require_known(kind);
  if (c.candidates < 1) fail("{}.candidates: got {}, expected >= 1", key, c.candidates);
  if (kind == kColumnShift) {
    check_column_alignment(c.columns(), key);
  } else {
    check_bev_rotation(c.bev(), key);
  }
}

RerankConfig rerank_config(const std::string& kind,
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

std::size_t rerank_width(const std::string& kind, const RerankConfig& config, int channels) {
  require_known(kind);
  return kind == kColumnShift ? column_signature_size(config.columns(), channels)
                              : bev_signature_size(config.bev(), channels);
}

int rerank_channels(const std::string& kind, const RerankConfig& config, std::size_t width) {
  const std::size_t per_channel = rerank_width(kind, config, 1);
  if (width == 0 || width % per_channel != 0) {
    fail("{} re-ranking rows of width {}, expected a multiple of {} (one channel's)", kind, width,
         per_channel);
  }
  return static_cast<int>(width / per_channel);
}

std::vector<float> rerank_signature(const std::string& kind, const RerankConfig& config,
                                    const float* image, int channels, int height, int width) {
  require_known(kind);
  return kind == kColumnShift ? column_signature(image, channels, height, width, config.columns())
                              : bev_signature(image, channels, height, width, config.bev());
}

float aligned_distance(const std::string& kind, const RerankConfig& config, const float* query,
                       const float* candidate, int channels) {
  require_known(kind);
  return kind == kBevRotation
             ? align_bev(query, candidate, config.bev(), channels).distance
             : align_columns(query, candidate, config.columns(), channels).distance;
}

YawAlignment align_rows(const std::string& kind, const RerankConfig& config, const float* query,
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
