#include "projection/bev_rotation.h"

#include <cmath>

#include "core/error.h"

namespace lidarpr::projection {
namespace {

/// Whether cell (row, column) of a cells x cells grid lies within the inscribed disk.
bool in_disk(int row, int column, int cells) {
  const double x = column + 0.5 - cells / 2.0, y = cells / 2.0 - (row + 0.5);
  return x * x + y * y <= (cells / 2.0) * (cells / 2.0);
}

}  // namespace

void check_bev_rotation(const BevRotationConfig& config, const char* key) {
  if (config.cells < 2) fail("{}.cells: got {}, expected >= 2", key, config.cells);
  if (config.rotations < 1) fail("{}.rotations: got {}, expected >= 1", key, config.rotations);
}

std::size_t bev_signature_size(const BevRotationConfig& config, int channels) {
  return static_cast<std::size_t>(channels) * static_cast<std::size_t>(config.cells) *
         static_cast<std::size_t>(config.cells);
}

std::vector<float> bev_signature(const float* image, int channels, int height, int width,
                                 const BevRotationConfig& config) {
  check_bev_rotation(config, "rerank");
  const int G = config.cells;
  if (height < G || width < G || channels < 1) {
    fail("a BEV signature of {} x {} cells needs an image at least that large, got {} x {}", G, G,
         height, width);
  }
  std::vector<float> out(bev_signature_size(config, channels), 0.0f);
  const auto cells = static_cast<std::size_t>(G) * static_cast<std::size_t>(G);
  for (int c = 0; c < channels; ++c) {
    const float* plane = image + static_cast<std::size_t>(c) * static_cast<std::size_t>(height) *
                                     static_cast<std::size_t>(width);
    std::vector<double> sums(cells, 0.0), counts(cells, 0.0);
    for (int y = 0; y < height; ++y) {
      const int row = static_cast<int>(static_cast<long long>(y) * G / height);
      for (int x = 0; x < width; ++x) {
        const int column = static_cast<int>(static_cast<long long>(x) * G / width);
        sums[static_cast<std::size_t>(row * G + column)] +=
            plane[static_cast<std::size_t>(y) * width + x];
        counts[static_cast<std::size_t>(row * G + column)] += 1.0;
      }
    }
    // Standardised over the disk's cells: the channels' scales weigh alike in the cosine.
    double mean = 0, squares = 0, n = 0;
    for (int row = 0; row < G; ++row) {
      for (int column = 0; column < G; ++column) {
        if (!in_disk(row, column, G)) continue;
        const double v = sums[row * G + column] / counts[row * G + column];
        mean += v, squares += v * v, n += 1;
      }
    }
    mean /= n;
    const double variance = std::max(0.0, squares / n - mean * mean);
    const double scale = variance > 0 ? 1.0 / std::sqrt(variance) : 0.0;
    for (int row = 0; row < G; ++row) {
      for (int column = 0; column < G; ++column) {
        if (!in_disk(row, column, G)) continue;
        const auto k = static_cast<std::size_t>(row * G + column);
        out[c * cells + k] = static_cast<float>((sums[k] / counts[k] - mean) * scale);
      }
    }
  }
  return out;
}

BevAlignment align_bev(const float* query, const float* candidate, const BevRotationConfig& config,
                       int channels) {
  const int G = config.cells;
  const auto cells = static_cast<std::size_t>(G) * static_cast<std::size_t>(G);
  double candidate_norm = 0;
  for (std::size_t k = 0; k < cells * static_cast<std::size_t>(channels); ++k) {
    candidate_norm += double(candidate[k]) * candidate[k];
  }
  BevAlignment best;
  if (candidate_norm == 0) return best;
  candidate_norm = std::sqrt(candidate_norm);
  double best_distance = 3;
  for (int r = 0; r < config.rotations; ++r) {
    const double yaw = 2.0 * M_PI * r / config.rotations;
    const double cy = std::cos(yaw), sy = std::sin(yaw);
    // Cell (row, column) of the turned query takes the query cell its centre turns back
    // into: the point at p in the candidate's frame is at R(-yaw) p in the query's.
    double dot = 0, query_norm = 0;
    for (int row = 0; row < G; ++row) {
      for (int column = 0; column < G; ++column) {
        if (!in_disk(row, column, G)) continue;
        const double x = column + 0.5 - G / 2.0, y = G / 2.0 - (row + 0.5);
        const double qx = cy * x + sy * y, qy = -sy * x + cy * y;
        const int source_column = static_cast<int>(std::floor(qx + G / 2.0));
        const int source_row = static_cast<int>(std::floor(G / 2.0 - qy));
        if (source_column < 0 || source_column >= G || source_row < 0 || source_row >= G) continue;
        const auto to = static_cast<std::size_t>(row * G + column);
        const auto from = static_cast<std::size_t>(source_row * G + source_column);
        for (int c = 0; c < channels; ++c) {
          const double q = query[c * cells + from];
          dot += q * candidate[c * cells + to];
          query_norm += q * q;
        }
      }
    }
    if (query_norm == 0) continue;
    const double distance = 1.0 - dot / (std::sqrt(query_norm) * candidate_norm);
    if (distance < best_distance) {
      best_distance = distance;
      const double degrees = std::remainder(yaw * 180.0 / M_PI, 360.0);
      best = {static_cast<float>(distance), degrees == -180.0 ? 180.0 : degrees};
    }
  }
  return best;
}

}  // namespace lidarpr::projection
