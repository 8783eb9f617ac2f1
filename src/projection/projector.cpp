#include "projection/projector.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "projection/preprocess.h"

namespace lidarpr::projection {
namespace {

constexpr double kTwoPi = 2.0 * M_PI;
constexpr double kRadToDeg = 180.0 / M_PI;

/// Angle wrapped to [-pi, pi).
double wrap_angle(double a) {
  a = std::fmod(a + M_PI, kTwoPi);
  if (a < 0) a += kTwoPi;
  return a - M_PI;
}

std::int32_t floor_index(double v, int size) {
  if (!(v >= 0) || v >= size) return -1;
  return static_cast<std::int32_t>(v);
}

template <typename Section>
ProjectionSpec common_spec(ProjectionKind kind, const Section& s) {
  const std::string key = "projection." + projection_name(kind);
  ProjectionSpec spec;
  spec.kind = kind;
  if (s.channels.empty()) fail("{}.channels: expected at least one channel", key);
  for (const auto& name : s.channels) {
    spec.channels.push_back(with_context(key + ".channels", [&] { return parse_channel(name); }));
  }
  if (s.height < 1 || s.width < 1)
    fail("{}: height and width must be >= 1, got {}x{}", key, s.height, s.width);
  spec.height = s.height;
  spec.width = s.width;
  spec.native_height = s.height;
  spec.native_width = s.width;
  spec.collision = s.collision;
  spec.normalisation = s.normalisation;
  spec.z_min = s.z_min;
  spec.z_max = s.z_max;
  spec.intensity_max = s.intensity_max;
  spec.max_range = s.max_range;
  spec.density_max = s.density_max;
  if (s.normalisation == Normalisation::kFixed) {
    if (!(s.z_max > s.z_min))
      fail("{}: z_max ({}) must be above z_min ({})", key, s.z_max, s.z_min);
    if (!(s.intensity_max > 0)) fail("{}.intensity_max must be > 0, got {}", key, s.intensity_max);
    if (!(s.max_range > 0)) fail("{}.max_range must be > 0 [m], got {}", key, s.max_range);
    if (!(s.density_max > 0)) fail("{}.density_max must be > 0, got {}", key, s.density_max);
  }
  return spec;
}

}  // namespace

ProjectionSpec make_spec(ProjectionKind kind, const ProjectionConfig& config, int beam_rows) {
  switch (kind) {
    case ProjectionKind::kBev: {
      auto spec = common_spec(kind, config.bev);
      spec.extent = config.bev.extent;
      spec.extent_m = config.bev.half_extent;
      if (spec.extent == Extent::kFixed && !(spec.extent_m > 0)) {
        fail("projection.bev.half_extent must be > 0 [m], got {}", spec.extent_m);
      }
      return spec;
    }
    case ProjectionKind::kPolar: {
      auto spec = common_spec(kind, config.polar);
      spec.extent = config.polar.extent;
      spec.extent_m = config.polar.max_radius;
      if (spec.extent == Extent::kFixed && !(spec.extent_m > 0)) {
        fail("projection.polar.max_radius must be > 0 [m], got {}", spec.extent_m);
      }
      return spec;
    }
    case ProjectionKind::kRange: {
      auto spec = common_spec(kind, config.range);
      if (config.range.native_width < 1) {
        fail("projection.range.native_width must be >= 1, got {}", config.range.native_width);
      }
      spec.native_height = beam_rows;
      spec.native_width = config.range.native_width;
      return spec;
    }
    case ProjectionKind::kFront: {
      const auto& f = config.front;
      auto spec = common_spec(kind, f);
      if (f.native_width < 1)
        fail("projection.front.native_width must be >= 1, got {}", f.native_width);
      if (!(f.fov_max_deg > f.fov_min_deg) || f.fov_min_deg < -180 || f.fov_max_deg > 180) {
        fail("projection.front: expected -180 <= fov_min_deg < fov_max_deg <= 180, got [{}, {}]",
             f.fov_min_deg, f.fov_max_deg);
      }
      spec.native_height = beam_rows;
      spec.native_width = f.native_width;
      spec.fov_min_deg = f.fov_min_deg;
      spec.fov_max_deg = f.fov_max_deg;
      spec.min_range = f.min_range;
      return spec;
    }
  }
  LIDARPR_CHECK(false, "unknown projection kind {}", static_cast<int>(kind));
}

bool projection_enabled(ProjectionKind kind, const ProjectionConfig& config) {
  switch (kind) {
    case ProjectionKind::kBev:
      return config.bev.enabled;
    case ProjectionKind::kPolar:
      return config.polar.enabled;
    case ProjectionKind::kRange:
      return config.range.enabled;
    case ProjectionKind::kFront:
      return config.front.enabled;
  }
  return false;
}

std::vector<ProjectionKind> enabled_projections(const ProjectionConfig& config) {
  std::vector<ProjectionKind> kinds;
  for (const auto kind : kAllProjections) {
    if (projection_enabled(kind, config)) kinds.push_back(kind);
  }
  return kinds;
}

bool needs_curvature(const ProjectionConfig& config) {
  const auto has = [](const std::vector<std::string>& channels) {
    return std::find(channels.begin(), channels.end(), "curvature") != channels.end();
  };
  return (config.bev.enabled && has(config.bev.channels)) ||
         (config.polar.enabled && has(config.polar.channels)) ||
         (config.range.enabled && has(config.range.channels)) ||
         (config.front.enabled && has(config.front.channels));
}

Projector::Projector(ProjectionKind kind, const ProjectionConfig& config,
                     const data::SensorModel& sensor)
    : spec_(make_spec(kind, config, sensor.rings())), beams_(sensor) {}

std::vector<std::int32_t> Projector::pixels(const ProcessedScan& scan, double yaw_rad) const {
  const auto& s = spec_;
  const std::size_t n = scan.size();
  std::vector<std::int32_t> pix(n, -1);
  const int H = s.native_height, W = s.native_width;
  const double c = std::cos(yaw_rad), sn = std::sin(yaw_rad);
  // Angles from the scan when preprocessing computed them, else computed here.
  std::vector<double> local_azimuth, local_elevation;
  const bool angular = s.kind != ProjectionKind::kBev;
  const bool have_angles = scan.azimuth.size() == n && scan.elevation_deg.size() == n;
  if (angular && !have_angles) {
    ProcessedScan copy;
    copy.points = scan.points;
    compute_angles(copy);
    local_azimuth = std::move(copy.azimuth);
    local_elevation = std::move(copy.elevation_deg);
  }
  const std::vector<double>& azimuth = have_angles ? scan.azimuth : local_azimuth;
  const std::vector<double>& elevation_deg = have_angles ? scan.elevation_deg : local_elevation;
  const auto horizontal = [&](std::size_t i) {
    const double x = scan.points[i].x, y = scan.points[i].y;
    return std::sqrt(x * x + y * y);
  };
  switch (s.kind) {
    case ProjectionKind::kBev: {
      std::vector<double> xr(n), yr(n);
      for (std::size_t i = 0; i < n; ++i) {
        const auto& p = scan.points[i];
        xr[i] = c * p.x - sn * p.y;
        yr[i] = sn * p.x + c * p.y;
      }
      if (s.extent == Extent::kFixed) {
        // Sensor at the centre pixel corner (W/2, H/2); column from x, row from -y.
        const double R = s.extent_m;
        for (std::size_t i = 0; i < n; ++i) {
          const auto col = floor_index((xr[i] + R) / (2 * R) * W, W);
          const auto row = floor_index((R - yr[i]) / (2 * R) * H, H);
          if (col >= 0 && row >= 0) pix[i] = row * W + col;
        }
      } else if (n > 0) {
        // The paper: each axis scaled by the scan's own min/max onto [0, size - 1].
        const auto [xlo, xhi] = std::minmax_element(xr.begin(), xr.end());
        const auto [ylo, yhi] = std::minmax_element(yr.begin(), yr.end());
        const double xmin = *xlo, xspan = *xhi - *xlo, ymax = *yhi, yspan = *yhi - *ylo;
        for (std::size_t i = 0; i < n; ++i) {
          const int col = xspan > 0 ? static_cast<int>((xr[i] - xmin) / xspan * (W - 1)) : 0;
          const int row = yspan > 0 ? static_cast<int>((ymax - yr[i]) / yspan * (H - 1)) : 0;
          pix[i] = std::min(row, H - 1) * W + std::min(col, W - 1);
        }
      }
      break;
    }
    case ProjectionKind::kPolar: {
      if (s.extent == Extent::kFixed) {
        const double R = s.extent_m;
        const double shift = yaw_rad * W / kTwoPi;
        for (std::size_t i = 0; i < n; ++i) {
          const auto row = floor_index(horizontal(i) / R * H, H);
          if (row < 0) continue;
          const double u = (azimuth[i] + M_PI) / kTwoPi * W + shift;
          auto col = static_cast<std::int64_t>(std::floor(u)) % W;
          if (col < 0) col += W;
          pix[i] = row * W + static_cast<std::int32_t>(col);
        }
      } else if (n > 0) {
        std::vector<double> r(n), a(n);
        for (std::size_t i = 0; i < n; ++i) {
          r[i] = horizontal(i);
          a[i] = yaw_rad == 0 ? azimuth[i] : wrap_angle(azimuth[i] + yaw_rad);
        }
        const double rmax = *std::max_element(r.begin(), r.end());
        const auto [alo, ahi] = std::minmax_element(a.begin(), a.end());
        const double amin = *alo, aspan = *ahi - *alo;
        for (std::size_t i = 0; i < n; ++i) {
          const int row = rmax > 0 ? static_cast<int>(r[i] / rmax * (H - 1)) : 0;
          const int col = aspan > 0 ? static_cast<int>((a[i] - amin) / aspan * (W - 1)) : 0;
          pix[i] = std::min(row, H - 1) * W + std::min(col, W - 1);
        }
      }
      break;
    }
    case ProjectionKind::kRange: {
      // u = 0.5 * (1 - azimuth / pi) * W: azimuth pi (behind, left) at column 0, forward
      // at W / 2. Rotating by yaw adds yaw to the azimuth, i.e. shifts u by -yaw W / 2pi.
      const double shift = -yaw_rad * W / kTwoPi;
      for (std::size_t i = 0; i < n; ++i) {
        const int row = beams_.row_of(elevation_deg[i]);
        const double u = 0.5 * (1.0 - azimuth[i] / M_PI) * W + shift;
        auto col = static_cast<std::int64_t>(std::floor(u)) % W;
        if (col < 0) col += W;
        pix[i] = row * W + static_cast<std::int32_t>(col);
      }
      break;
    }
    case ProjectionKind::kFront: {
      const double span = s.fov_max_deg - s.fov_min_deg;
      for (std::size_t i = 0; i < n; ++i) {
        if (scan.range[i] < s.min_range) continue;
        const double a = (yaw_rad == 0 ? azimuth[i] : wrap_angle(azimuth[i] + yaw_rad)) * kRadToDeg;
        if (a < s.fov_min_deg || a > s.fov_max_deg) continue;
        // The paper's u = (theta - a_min) / (a_max - a_min) * W: column 0 at a_min (the
        // right edge of the window seen from the sensor), unlike the range image.
        const int col = std::min(static_cast<int>((a - s.fov_min_deg) / span * W), W - 1);
        const int row = beams_.row_of(elevation_deg[i]);
        pix[i] = row * W + col;
      }
      break;
    }
  }
  return pix;
}

Image Projector::project_native(const ProcessedScan& scan, double yaw_rad) const {
  const auto& s = spec_;
  const auto pix = pixels(scan, yaw_rad);
  const std::size_t npix =
      static_cast<std::size_t>(s.native_height) * static_cast<std::size_t>(s.native_width);
  const bool uses_curvature =
      std::find(s.channels.begin(), s.channels.end(), Channel::kCurvature) != s.channels.end();
  if (uses_curvature && scan.curvature.size() != scan.size()) {
    fail("projection.{}: the curvature channel needs curvature for all {} points, got {}",
         projection_name(s.kind), scan.size(), scan.curvature.size());
  }
  const bool beam_view = s.kind == ProjectionKind::kRange || s.kind == ProjectionKind::kFront;

  // Per pixel: point count, the winning point for last/nearest, and the nearest point
  // (the range channel of range/front keeps the minimum range).
  std::vector<std::uint32_t> count(npix, 0);
  std::vector<std::int32_t> last(npix, -1), nearest(npix, -1);
  for (std::size_t i = 0; i < pix.size(); ++i) {
    const auto q = pix[i];
    if (q < 0) continue;
    const auto k = static_cast<std::size_t>(q);
    ++count[k];
    last[k] = static_cast<std::int32_t>(i);
    if (nearest[k] < 0 || scan.range[i] < scan.range[static_cast<std::size_t>(nearest[k])]) {
      nearest[k] = static_cast<std::int32_t>(i);
    }
  }
  const auto value = [&](Channel ch, std::size_t i) -> float {
    switch (ch) {
      case Channel::kZ:
        return scan.points[i].z;
      case Channel::kRange:
        return scan.range[i];
      case Channel::kIntensity:
        return scan.points[i].intensity;
      case Channel::kCurvature:
        return scan.curvature[i];
      case Channel::kDensity:
        return 1.0f;
    }
    return 0.0f;
  };

  Image image(static_cast<int>(s.channels.size()), s.native_height, s.native_width);
  for (std::size_t c = 0; c < s.channels.size(); ++c) {
    const Channel ch = s.channels[c];
    float* out = image.plane(static_cast<int>(c));
    Collision rule = s.collision;
    if (ch == Channel::kRange && beam_view) rule = Collision::kNearest;
    if (ch == Channel::kDensity) {
      for (std::size_t k = 0; k < npix; ++k) out[k] = static_cast<float>(count[k]);
    } else if (rule == Collision::kLast || rule == Collision::kNearest) {
      const auto& winner = rule == Collision::kLast ? last : nearest;
      for (std::size_t k = 0; k < npix; ++k) {
        if (winner[k] >= 0) out[k] = value(ch, static_cast<std::size_t>(winner[k]));
      }
    } else {
      std::vector<float> acc(
          npix, rule == Collision::kMax ? -std::numeric_limits<float>::infinity() : 0.0f);
      for (std::size_t i = 0; i < pix.size(); ++i) {
        if (pix[i] < 0) continue;
        auto& a = acc[static_cast<std::size_t>(pix[i])];
        const float v = value(ch, i);
        a = rule == Collision::kMax ? std::max(a, v) : a + v;
      }
      for (std::size_t k = 0; k < npix; ++k) {
        if (count[k] > 0)
          out[k] = rule == Collision::kMax ? acc[k] : acc[k] / static_cast<float>(count[k]);
      }
    }

    // Normalisation to [0, 1]; empty pixels stay 0.
    float offset = 0, scale = 1;
    if (s.normalisation == Normalisation::kFixed) {
      switch (ch) {
        case Channel::kZ:
          offset = static_cast<float>(s.z_min);
          scale = static_cast<float>(1.0 / (s.z_max - s.z_min));
          break;
        case Channel::kRange:
          scale = static_cast<float>(1.0 / s.max_range);
          break;
        case Channel::kIntensity:
          scale = static_cast<float>(1.0 / s.intensity_max);
          break;
        case Channel::kCurvature:
          break;  // already min-max normalised per scan
        case Channel::kDensity:
          scale = static_cast<float>(1.0 / s.density_max);
          break;
      }
    } else if (ch == Channel::kRange) {
      scale = scan.max_range > 0 ? 1.0f / scan.max_range : 0.0f;  // the paper: / per-scan r_max
    } else {
      float lo = std::numeric_limits<float>::infinity(), hi = -lo;
      for (std::size_t k = 0; k < npix; ++k) {
        if (count[k] == 0) continue;
        lo = std::min(lo, out[k]);
        hi = std::max(hi, out[k]);
      }
      if (ch == Channel::kDensity) lo = 0;  // counts scale by the maximum count
      offset = lo;
      scale = hi > lo ? 1.0f / (hi - lo) : 0.0f;
    }
    for (std::size_t k = 0; k < npix; ++k) {
      if (count[k] == 0) continue;
      out[k] = std::clamp((out[k] - offset) * scale, 0.0f, 1.0f);
    }
  }
  return image;
}

Image Projector::project(const ProcessedScan& scan, double yaw_rad) const {
  Image native = project_native(scan, yaw_rad);
  if (native.height == spec_.height && native.width == spec_.width) return native;
  return resize_image(native, spec_.height, spec_.width);
}

}  // namespace lidarpr::projection
