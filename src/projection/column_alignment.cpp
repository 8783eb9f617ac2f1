#include "projection/column_alignment.h"

#include <cmath>
#include <limits>

#include "core/error.h"

namespace lidarpr::projection {

void check_column_alignment(const ColumnAlignmentConfig& config, const char* key) {
  if (config.sectors < 1) fail("{}.sectors: got {}, expected >= 1", key, config.sectors);
  if (config.bands < 1) fail("{}.bands: got {}, expected >= 1", key, config.bands);
}

void require_azimuth_columns(ProjectionKind kind, const char* key) {
  if (kind == ProjectionKind::kRange || kind == ProjectionKind::kPolar) return;
  fail("{}: a yaw by column shift needs an image whose columns are azimuth (range, polar), not {}",
       key, projection_kind_names().name(kind));
}

std::size_t column_signature_size(const ColumnAlignmentConfig& config, int channels) {
  return static_cast<std::size_t>(config.sectors) * static_cast<std::size_t>(channels) *
         static_cast<std::size_t>(config.bands);
}

std::vector<float> column_signature(const float* image, int channels, int height, int width,
                                    const ColumnAlignmentConfig& config) {
  check_column_alignment(config, "rerank");
  if (width < config.sectors || height < config.bands || channels < 1) {
    fail(
        "a column signature of {} sectors x {} bands needs an image at least that wide and "
        "high, got {} x {} ({} channels)",
        config.sectors, config.bands, height, width, channels);
  }
  const int S = config.sectors, B = config.bands, C = channels;
  std::vector<double> sums(column_signature_size(config, C), 0.0);
  std::vector<double> counts(sums.size(), 0.0);
  // Pixel (y, x) falls in sector x * S / W and band y * B / H.
  for (int c = 0; c < C; ++c) {
    const float* plane = image + static_cast<std::size_t>(c) * static_cast<std::size_t>(height) *
                                     static_cast<std::size_t>(width);
    for (int y = 0; y < height; ++y) {
      const int band = static_cast<int>(static_cast<long long>(y) * B / height);
      for (int x = 0; x < width; ++x) {
        const int sector = static_cast<int>(static_cast<long long>(x) * S / width);
        const std::size_t k = (static_cast<std::size_t>(sector) * C + c) * B + band;
        sums[k] += plane[static_cast<std::size_t>(y) * width + x];
        counts[k] += 1.0;
      }
    }
  }
  std::vector<float> out(sums.size());
  for (int c = 0; c < C; ++c) {
    // Each channel standardised over the signature: ranges in metres and intensities in
    // [0, 1] weigh alike in the cosine.
    double mean = 0, squares = 0;
    const double n = static_cast<double>(S) * B;
    for (int s = 0; s < S; ++s) {
      for (int b = 0; b < B; ++b) {
        const std::size_t k = (static_cast<std::size_t>(s) * C + c) * B + b;
        const double v = sums[k] / counts[k];
        mean += v;
        squares += v * v;
      }
    }
    mean /= n;
    const double variance = std::max(0.0, squares / n - mean * mean);
    const double scale = variance > 0 ? 1.0 / std::sqrt(variance) : 0.0;
    for (int s = 0; s < S; ++s) {
      for (int b = 0; b < B; ++b) {
        const std::size_t k = (static_cast<std::size_t>(s) * C + c) * B + b;
        out[k] = static_cast<float>((sums[k] / counts[k] - mean) * scale);
      }
    }
  }
  return out;
}

ColumnAlignment align_columns(const float* query, const float* candidate,
                              const ColumnAlignmentConfig& config, int channels) {
  const int S = config.sectors;
  const auto width = static_cast<std::size_t>(channels) * static_cast<std::size_t>(config.bands);
  std::vector<double> query_norm(static_cast<std::size_t>(S)), candidate_norm(query_norm.size());
  for (int j = 0; j < S; ++j) {
    double q = 0, c = 0;
    for (std::size_t k = 0; k < width; ++k) {
      q += double(query[j * width + k]) * query[j * width + k];
      c += double(candidate[j * width + k]) * candidate[j * width + k];
    }
    query_norm[static_cast<std::size_t>(j)] = std::sqrt(q);
    candidate_norm[static_cast<std::size_t>(j)] = std::sqrt(c);
  }
  ColumnAlignment best{2.0f, 0};
  double best_distance = std::numeric_limits<double>::infinity();
  for (int s = 0; s < S; ++s) {
    double sum = 0;
    int used = 0;
    for (int j = 0; j < S; ++j) {
      const int m = (j + s) % S;
      const double qn = query_norm[static_cast<std::size_t>(j)];
      const double cn = candidate_norm[static_cast<std::size_t>(m)];
      if (qn == 0 || cn == 0) continue;
      double dot = 0;
      for (std::size_t k = 0; k < width; ++k)
        dot += double(query[j * width + k]) * candidate[m * width + k];
      sum += 1.0 - dot / (qn * cn);
      ++used;
    }
    if (used == 0) continue;
    const double distance = sum / used;
    if (distance < best_distance)
      best_distance = distance, best = {static_cast<float>(distance), s};
  }
  return best;
}

double shift_to_yaw_deg(int shift, const ColumnAlignmentConfig& config, ProjectionKind kind) {
  require_azimuth_columns(kind, "shift_to_yaw_deg");
  // Polar: the column grows with the azimuth; range: column = (1 - azimuth / pi) W / 2.
  const double sign = kind == ProjectionKind::kPolar ? 1.0 : -1.0;
  const double yaw = sign * 360.0 * shift / config.sectors;
  const double wrapped = std::remainder(yaw, 360.0);
  return wrapped == -180.0 ? 180.0 : wrapped;
}

}  // namespace lidarpr::projection
