#include "scancontext/scan_context.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace lidarpr::scancontext {
namespace {

/// Azimuth in degrees, [0, 360), counter-clockwise from +x.
double azimuth_deg(double x, double y) {
  double a = std::atan2(y, x) * 180.0 / M_PI;
  if (a < 0) a += 360.0;
  return a >= 360.0 ? 0.0 : a;
}

}  // namespace

void check_config(const ScanContextConfig& c) {
  if (c.rings < 1) fail("scan_context.rings: got {}, expected >= 1", c.rings);
  if (c.sectors < 1) fail("scan_context.sectors: got {}, expected >= 1", c.sectors);
  if (!(c.max_radius_m > 0))
    fail("scan_context.max_radius_m: got {}, expected > 0", c.max_radius_m);
  if (!(c.search_ratio >= 0 && c.search_ratio <= 1)) {
    fail("scan_context.search_ratio: got {}, expected in [0, 1]", c.search_ratio);
  }
  if (c.candidates < 1) fail("scan_context.candidates: got {}, expected >= 1", c.candidates);
}

ScanContext make_scan_context(const data::Scan& scan, const ScanContextConfig& config) {
  check_config(config);
  ScanContext out;
  out.rings = config.rings;
  out.sectors = config.sectors;
  constexpr float kEmpty = -std::numeric_limits<float>::infinity();
  out.values.assign(
      static_cast<std::size_t>(config.rings) * static_cast<std::size_t>(config.sectors), kEmpty);
  for (const auto& p : scan.points) {
    const double x = p.x, y = p.y;
    const double range = std::sqrt(x * x + y * y);
    if (!std::isfinite(range) || !std::isfinite(p.z) || range > config.max_radius_m) continue;
    const int ring = std::clamp(
        static_cast<int>(std::ceil(range / config.max_radius_m * config.rings)), 1, config.rings);
    const int sector = std::clamp(
        static_cast<int>(std::ceil(azimuth_deg(x, y) / 360.0 * config.sectors)), 1, config.sectors);
    float& bin =
        out.values[static_cast<std::size_t>(ring - 1) * static_cast<std::size_t>(config.sectors) +
                   static_cast<std::size_t>(sector - 1)];
    bin = std::max(bin, static_cast<float>(p.z + config.lidar_height_m));
  }
  for (float& v : out.values) {
    if (v == kEmpty) v = 0.0f;
  }
  return out;
}

std::vector<float> ring_key(const ScanContext& c) {
  std::vector<float> key(static_cast<std::size_t>(c.rings), 0.0f);
  for (int r = 0; r < c.rings; ++r) {
    double sum = 0;
    for (int s = 0; s < c.sectors; ++s) sum += c.at(r, s);
    key[static_cast<std::size_t>(r)] = static_cast<float>(sum / c.sectors);
  }
  return key;
}

std::vector<float> sector_key(const ScanContext& c) {
  std::vector<float> key(static_cast<std::size_t>(c.sectors), 0.0f);
  for (int s = 0; s < c.sectors; ++s) {
    double sum = 0;
    for (int r = 0; r < c.rings; ++r) sum += c.at(r, s);
    key[static_cast<std::size_t>(s)] = static_cast<float>(sum / c.rings);
  }
  return key;
}

double distance_at_shift(const ScanContext& query, const ScanContext& candidate, int shift) {
  // Column c of the candidate lands at (c + shift) mod sectors, so column j of the shifted
  // candidate is its column (j - shift) mod sectors.
  const int n = query.sectors;
  double similarity = 0;
  int columns = 0;
  for (int j = 0; j < n; ++j) {
    const int c = ((j - shift) % n + n) % n;
    double dot = 0, qq = 0, cc = 0;
    for (int r = 0; r < query.rings; ++r) {
      const double a = query.at(r, j), b = candidate.at(r, c);
      dot += a * b;
      qq += a * a;
      cc += b * b;
    }
    if (qq == 0 || cc == 0) continue;
    similarity += dot / (std::sqrt(qq) * std::sqrt(cc));
    ++columns;
  }
  return columns == 0 ? 1.0 : 1.0 - similarity / columns;
}

Alignment distance(const ScanContext& query, const ScanContext& candidate,
                   const ScanContextConfig& config) {
  if (query.rings != candidate.rings || query.sectors != candidate.sectors) {
    fail("Scan Context distance of a {}x{} and a {}x{} matrix (expected the same shape)",
         query.rings, query.sectors, candidate.rings, candidate.sectors);
  }
  const int n = query.sectors;
  const auto kq = sector_key(query), kc = sector_key(candidate);
  int best_key_shift = 0;
  double best_key_distance = std::numeric_limits<double>::infinity();
  for (int shift = 0; shift < n; ++shift) {
    double sum = 0;
    for (int j = 0; j < n; ++j) {
      const double d =
          kq[static_cast<std::size_t>(j)] - kc[static_cast<std::size_t>(((j - shift) % n + n) % n)];
      sum += d * d;
    }
    if (sum < best_key_distance) {
      best_key_distance = sum;
      best_key_shift = shift;
    }
  }
  const int radius = static_cast<int>(std::lround(0.5 * config.search_ratio * n));
  std::vector<int> shifts = {best_key_shift};
  for (int i = 1; i <= radius; ++i) {
    shifts.push_back((best_key_shift + i) % n);
    shifts.push_back(((best_key_shift - i) % n + n) % n);
  }
  std::sort(shifts.begin(), shifts.end());
  shifts.erase(std::unique(shifts.begin(), shifts.end()), shifts.end());
  Alignment best{std::numeric_limits<double>::infinity(), 0};
  for (const int shift : shifts) {
    const double d = distance_at_shift(query, candidate, shift);
    if (d < best.distance) best = {d, shift};
  }
  return best;
}

}  // namespace lidarpr::scancontext
