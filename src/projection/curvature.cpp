#include "projection/curvature.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/error.h"
#include "projection/nearest_neighbours.h"

namespace lidarpr::projection {
namespace {

/// cos(acos(r) / 3 + 2 pi / 3) for r in [-1, 1]: the cosine in the closed form of a
/// symmetric 3x3 matrix's smallest eigenvalue, without libm. arccos from Abramowitz &
/// Stegun 4.4.46 (|error| <= 2e-8 rad); the result is -cos(y), y = (pi - acos(r)) / 3 in
/// [0, pi / 3], from its Taylor series to y^10 (|error| < 4e-9).
double smallest_root_cosine(double r) {
  const double x = std::abs(r);
  const double poly =
      1.5707963050 +
      x * (-0.2145988016 +
           x * (0.0889789874 +
                x * (-0.0501743046 +
                     x * (0.0308918810 +
                          x * (-0.0170881256 + x * (0.0066700901 + x * -0.0012624911))))));
  const double acos_x = std::sqrt(1.0 - x) * poly;
  const double acos_r = r >= 0 ? acos_x : M_PI - acos_x;
  const double y = (M_PI - acos_r) / 3.0;
  const double y2 = y * y;
  const double cos_y =
      1.0 + y2 * (-1.0 / 2 +
                  y2 * (1.0 / 24 + y2 * (-1.0 / 720 + y2 * (1.0 / 40320 + y2 * (-1.0 / 3628800)))));
  return -cos_y;
}

/// Weighted sums of a neighbourhood's offsets (w, w x, ..., w z z) about a reference point
/// (the query), which keeps the sums small and the covariance well conditioned in float
/// input. T is double (one point at a time) or Float4 (four window cells at a time).
template <typename T>
struct MomentSums {
  T n{}, sx{}, sy{}, sz{}, sxx{}, sxy{}, sxz{}, syy{}, syz{}, szz{};
  /// Adds the offset (x, y, z) with weight w (1 or 0).
  void add(T x, T y, T z, T w) {
    const T wx = w * x, wy = w * y, wz = w * z;
    n += w;
    sx += wx;
    sy += wy;
    sz += wz;
    sxx += wx * x;
    sxy += wx * y;
    sxz += wx * z;
    syy += wy * y;
    syz += wy * z;
    szz += wz * z;
  }
};

struct Moments : MomentSums<double> {
  /// lambda_min / trace of the covariance; 0 when undefined. covariance_curvature (the
  /// tests' reference) takes the closed form's arccos and cosine from libm; both per-point
  /// paths (`approximate_trig`) from smallest_root_cosine, several times cheaper and within
  /// 1e-8 of libm.
  double kappa(bool approximate_trig = false) const {
    if (n < 3) return 0.0;
    const double mx = sx / n, my = sy / n, mz = sz / n;
    const double a00 = sxx / n - mx * mx, a01 = sxy / n - mx * my, a02 = sxz / n - mx * mz;
    const double a11 = syy / n - my * my, a12 = syz / n - my * mz, a22 = szz / n - mz * mz;
    const double trace = a00 + a11 + a22;
    if (!(trace > 1e-18)) return 0.0;
    // Smallest eigenvalue of a symmetric 3x3 matrix in closed form (trigonometric method).
    const double q = trace / 3.0;
    const double p1 = a01 * a01 + a02 * a02 + a12 * a12;
    const double b00 = a00 - q, b11 = a11 - q, b22 = a22 - q;
    const double p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * p1;
    if (p2 <= 1e-30 * trace * trace) return 1.0 / 3.0;  // isotropic: three equal eigenvalues
    const double p = std::sqrt(p2 / 6.0);
    const double det = b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02) +
                       a02 * (a01 * a12 - b11 * a02);
    const double r = std::clamp(det / (2.0 * p * p * p), -1.0, 1.0);
    double cosine = 0;
    if (approximate_trig) {
      cosine = smallest_root_cosine(r);
    } else {
      const double phi = std::acos(r) / 3.0;
      cosine = std::cos(phi + 2.0 * M_PI / 3.0);
    }
    const double smallest = q + 2.0 * p * cosine;
    return std::clamp(smallest / trace, 0.0, 1.0 / 3.0);
  }
};

/// Four floats in one SIMD register (GCC/Clang vector extension: SSE on x86-64 without
/// -march, NEON on ARM, scalar code elsewhere). The window loops below use it explicitly:
/// their float sums are reductions the compiler will not vectorise by itself without
/// -ffast-math.
using Float4 = float __attribute__((vector_size(16)));
constexpr std::size_t kLanes = 4;

Float4 load4(const float* p) {
  Float4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

Float4 splat(float v) {
  return Float4{v, v, v, v};
}

float sum4(Float4 v) {
  return (v[0] + v[1]) + (v[2] + v[3]);
}

/// Offsets from the query point (px, py, pz) of `cols` consecutive grid cells into the
/// window arrays: cells beyond the gate (and empty NaN cells) as +inf distance, offset 0.
void gather_cells(const float* __restrict qx, const float* __restrict qy,
                  const float* __restrict qz, std::size_t cols, float px, float py, float pz,
                  float gate2, float* __restrict d2, float* __restrict dx, float* __restrict dy,
                  float* __restrict dz) {
  constexpr float kFar = std::numeric_limits<float>::infinity();
  for (std::size_t c = 0; c < cols; ++c) {
    const float ex = qx[c] - px, ey = qy[c] - py, ez = qz[c] - pz;
    const float e2 = ex * ex + ey * ey + ez * ez;
    const bool keep = e2 <= gate2;  // false for empty (NaN) cells
    d2[c] = keep ? e2 : kFar;
    dx[c] = keep ? ex : 0.0f;
    dy[c] = keep ? ey : 0.0f;
    dz[c] = keep ? ez : 0.0f;
  }
}

/// Number of finite distances among d2[0, n) and their maximum (0 when none); n is a
/// multiple of kLanes.
void count_finite(const float* d2, std::size_t n, float& count, float& max) {
  const Float4 far = splat(std::numeric_limits<float>::infinity()), zero = splat(0), one = splat(1);
  Float4 lane_count = zero, lane_max = zero;
  for (std::size_t j = 0; j < n; j += kLanes) {
    const Float4 v = load4(d2 + j);
    const auto finite = v < far;
    lane_count += finite ? one : zero;
    const Float4 kept = finite ? v : zero;
    lane_max = kept > lane_max ? kept : lane_max;
  }
  count = sum4(lane_count);
  max = std::max(std::max(lane_max[0], lane_max[1]), std::max(lane_max[2], lane_max[3]));
}

/// Number of distances among d2[0, n) at most `limit`; n is a multiple of kLanes.
float count_within(const float* d2, std::size_t n, float limit) {
  const Float4 zero = splat(0), one = splat(1), bound = splat(limit);
  Float4 lane_count = zero;
  for (std::size_t j = 0; j < n; j += kLanes) lane_count += load4(d2 + j) <= bound ? one : zero;
  return sum4(lane_count);
}

/// Moments (about the query point) of the window offsets whose distance is at most
/// `limit`; n is a multiple of kLanes. Summed in float per lane: the offsets are small
/// (within the gate). Offsets of cells beyond the gate are 0 (gather_cells).
Moments window_moments(const float* d2, const float* dx, const float* dy, const float* dz,
                       std::size_t n, float limit) {
  const Float4 zero = splat(0), one = splat(1), bound = splat(limit);
  MomentSums<Float4> lanes;
  for (std::size_t j = 0; j < n; j += kLanes) {
    lanes.add(load4(dx + j), load4(dy + j), load4(dz + j), load4(d2 + j) <= bound ? one : zero);
  }
  Moments m;
  m.n = sum4(lanes.n);
  m.sx = sum4(lanes.sx);
  m.sy = sum4(lanes.sy);
  m.sz = sum4(lanes.sz);
  m.sxx = sum4(lanes.sxx);
  m.sxy = sum4(lanes.sxy);
  m.sxz = sum4(lanes.sxz);
  m.syy = sum4(lanes.syy);
  m.syz = sum4(lanes.syz);
  m.szz = sum4(lanes.szz);
  return m;
}

/// Two doubles in one SIMD register (SSE2 on x86-64, NEON on ARM).
using Double2 = double __attribute__((vector_size(16)));

/// Moments of a neighbourhood's offsets from `origin`, in double, two neighbours at a time
/// (the order of the sums is the only difference from one at a time: ~1e-16 relative).
Moments neighbourhood_moments(const Neighbourhood& neighbours, const data::Point& origin) {
  MomentSums<Double2> lanes;
  const Double2 one = {1, 1};
  std::size_t j = 0;
  for (; j + 2 <= neighbours.count; j += 2) {
    const Double2 x = {static_cast<double>(neighbours.x[j]) - origin.x,
                       static_cast<double>(neighbours.x[j + 1]) - origin.x};
    const Double2 y = {static_cast<double>(neighbours.y[j]) - origin.y,
                       static_cast<double>(neighbours.y[j + 1]) - origin.y};
    const Double2 z = {static_cast<double>(neighbours.z[j]) - origin.z,
                       static_cast<double>(neighbours.z[j + 1]) - origin.z};
    lanes.add(x, y, z, one);
  }
  Moments m;
  m.n = lanes.n[0] + lanes.n[1];
  m.sx = lanes.sx[0] + lanes.sx[1];
  m.sy = lanes.sy[0] + lanes.sy[1];
  m.sz = lanes.sz[0] + lanes.sz[1];
  m.sxx = lanes.sxx[0] + lanes.sxx[1];
  m.sxy = lanes.sxy[0] + lanes.sxy[1];
  m.sxz = lanes.sxz[0] + lanes.sxz[1];
  m.syy = lanes.syy[0] + lanes.syy[1];
  m.syz = lanes.syz[0] + lanes.syz[1];
  m.szz = lanes.szz[0] + lanes.szz[1];
  for (; j < neighbours.count; ++j) {
    m.add(static_cast<double>(neighbours.x[j]) - origin.x,
          static_cast<double>(neighbours.y[j]) - origin.y,
          static_cast<double>(neighbours.z[j]) - origin.z, 1.0);
  }
  return m;
}

}  // namespace

double covariance_curvature(const std::vector<data::Point>& points) {
  if (points.size() < 3) return 0.0;
  Moments m;
  const auto& o = points.front();
  for (const auto& p : points) m.add(p.x - o.x, p.y - o.y, p.z - o.z, 1.0);
  return m.kappa();
}

std::vector<float> curvature_exact(const std::vector<data::Point>& points, int k) {
  if (k < 3) fail("preprocess.curvature.k must be >= 3, got {}", k);
  std::vector<float> kappa(points.size(), 0.0f);
  if (points.size() < 3) return kappa;
  for_each_k_nearest(
      points, static_cast<std::size_t>(k), [&](std::size_t i, const Neighbourhood& neighbours) {
        kappa[i] = static_cast<float>(
            neighbourhood_moments(neighbours, points[i]).kappa(/*approximate_trig=*/true));
      });
  return kappa;
}

std::vector<float> curvature_fast(const std::vector<data::Point>& points,
                                  const std::vector<std::uint16_t>& beam_row, int beam_rows,
                                  const CurvatureConfig& config, int azimuth_bins,
                                  const std::vector<double>* azimuth) {
  if (config.k < 3) fail("preprocess.curvature.k must be >= 3, got {}", config.k);
  if (beam_row.size() != points.size()) {
    fail("curvature: {} points but {} beam rows", points.size(), beam_row.size());
  }
  if (beam_rows < 1 || azimuth_bins < 1) {
    fail("curvature: the fast grid needs >= 1 beam row and azimuth bin, got {} x {}", beam_rows,
         azimuth_bins);
  }
  const int row_radius = config.fast_row_radius;
  if (row_radius < 0) fail("preprocess.curvature.fast_row_radius must be >= 0, got {}", row_radius);
  // Auto width: a window of about 2k cells, so that k neighbours remain after holes and
  // the distance gate.
  const int rows_in_window = 2 * row_radius + 1;
  const int col_radius =
      config.fast_col_radius > 0
          ? config.fast_col_radius
          : std::max(1, (2 * config.k + rows_in_window - 1) / rows_in_window / 2);
  if (2 * col_radius + 1 > azimuth_bins) {
    fail("preprocess.curvature.fast_col_radius {} spans more than the {} azimuth bins", col_radius,
         azimuth_bins);
  }
  const float gate2 = static_cast<float>(config.fast_max_distance * config.fast_max_distance);

  // The grid, structure of arrays, one return per cell (the nearest), columns padded by
  // col_radius on both sides with wrapped copies so a window never needs a modulo. Empty
  // cells hold NaN, which fails every distance comparison.
  const int padded = azimuth_bins + 2 * col_radius;
  const std::size_t cells = static_cast<std::size_t>(beam_rows) * static_cast<std::size_t>(padded);
  constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
  std::vector<float> gx(cells, kNan), gy(cells, kNan), gz(cells, kNan), gr(cells, kNan);
  std::vector<std::int32_t> owner(cells, -1);
  std::vector<std::uint32_t> cell_of(points.size());
  const double bin_scale = azimuth_bins / (2.0 * M_PI);
  const bool have_azimuth = azimuth != nullptr && azimuth->size() == points.size();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    const double a = have_azimuth ? (*azimuth)[i]
                                  : std::atan2(static_cast<double>(p.y), static_cast<double>(p.x));
    auto col = static_cast<std::int64_t>(std::floor((a + M_PI) * bin_scale));
    col = std::clamp<std::int64_t>(col, 0, azimuth_bins - 1);
    const std::size_t row =
        std::min<std::size_t>(beam_row[i], static_cast<std::size_t>(beam_rows - 1));
    const std::size_t cell =
        row * static_cast<std::size_t>(padded) + static_cast<std::size_t>(col + col_radius);
    cell_of[i] = static_cast<std::uint32_t>(cell);
    const float r2 = p.x * p.x + p.y * p.y + p.z * p.z;
    if (owner[cell] < 0 || r2 < gr[cell]) {
      gx[cell] = p.x;
      gy[cell] = p.y;
      gz[cell] = p.z;
      gr[cell] = r2;
      owner[cell] = static_cast<std::int32_t>(i);
    }
  }
  for (int row = 0; row < beam_rows; ++row) {
    const std::size_t base = static_cast<std::size_t>(row) * static_cast<std::size_t>(padded);
    for (int c = 0; c < col_radius; ++c) {
      const std::size_t left = base + static_cast<std::size_t>(c);
      const std::size_t left_src = base + static_cast<std::size_t>(azimuth_bins + c);
      const std::size_t right = base + static_cast<std::size_t>(azimuth_bins + col_radius + c);
      const std::size_t right_src = base + static_cast<std::size_t>(col_radius + c);
      for (auto* g : {&gx, &gy, &gz}) {
        (*g)[left] = (*g)[left_src];
        (*g)[right] = (*g)[right_src];
      }
      owner[left] = owner[left_src];
      owner[right] = owner[right_src];
    }
  }

  const std::size_t k = static_cast<std::size_t>(config.k);
  const std::size_t window_cols = static_cast<std::size_t>(2 * col_radius + 1);
  // Window cells plus the point itself, rounded up to whole lane blocks.
  const std::size_t window =
      (static_cast<std::size_t>(rows_in_window) * window_cols + 1 + kLanes - 1) / kLanes * kLanes;
  std::vector<float> kappa(points.size(), 0.0f);
  // Offsets of the window cells: a copy without branches into small arrays (gather_cells),
  // padded to whole lane blocks with +inf distances, for the vector loops below.
  std::vector<float> d2(window), dx(window), dy(window), dz(window);
  float* win_d2 = d2.data();
  float* win_dx = dx.data();
  float* win_dy = dy.data();
  float* win_dz = dz.data();
  const float* grid_x = gx.data();
  const float* grid_y = gy.data();
  const float* grid_z = gz.data();
  constexpr float kFar = std::numeric_limits<float>::infinity();
  const float kf = static_cast<float>(k);
  const float tolerance =
      static_cast<float>(k / 15);  // 2 for k = 30: no measurable change in agreement
  float previous_limit = 0;        // neighbouring points have similar k-th distances
  for (std::size_t i = 0; i < points.size(); ++i) {
    const float px = points[i].x, py = points[i].y,
                pz = points[i].z;  // locals: the stores below may alias points
    const std::size_t cell = cell_of[i];
    const int row = static_cast<int>(cell / static_cast<std::size_t>(padded));
    const std::size_t col0 =
        cell % static_cast<std::size_t>(padded) - static_cast<std::size_t>(col_radius);
    std::size_t n = 0;
    for (int r = std::max(0, row - row_radius); r <= std::min(beam_rows - 1, row + row_radius);
         ++r) {
      const std::size_t base =
          static_cast<std::size_t>(r) * static_cast<std::size_t>(padded) + col0;
      gather_cells(grid_x + base, grid_y + base, grid_z + base, window_cols, px, py, pz, gate2,
                   win_d2 + n, win_dx + n, win_dy + n, win_dz + n);
      n += window_cols;
    }
    if (owner[cell] !=
        static_cast<std::int32_t>(i)) {  // the point itself, when another return owns its cell
      win_d2[n] = win_dx[n] = win_dy[n] = win_dz[n] = 0;
      ++n;
    }
    for (; n % kLanes != 0; ++n) {
      win_d2[n] = kFar;
      win_dx[n] = win_dy[n] = win_dz[n] = 0;
    }
    float candidates = 0, hi = 0;
    count_finite(win_d2, n, candidates, hi);
    // More candidates than k: keep about the k nearest. The k-th distance is found by
    // bisection on a distance threshold (branch-free counts over the window), three times
    // cheaper than a selection algorithm here; it stops when the kept count is within
    // k / 15 of k (or after 12 steps).
    float limit = gate2;
    if (candidates > kf) {
      float lo = 0;
      limit = previous_limit > 0 && previous_limit < hi ? previous_limit : 0.5f * hi;
      for (int iteration = 0; iteration < 12; ++iteration) {
        const float count = count_within(win_d2, n, limit);
        if (count + tolerance >= kf && count <= kf + tolerance) break;
        (count > kf ? hi : lo) = limit;
        limit = 0.5f * (lo + hi);
      }
      previous_limit = limit;
    }
    const Moments m = window_moments(win_d2, win_dx, win_dy, win_dz, n, limit);
    kappa[i] = static_cast<float>(m.kappa(/*approximate_trig=*/true));
  }
  return kappa;
}

void min_max_normalise(std::vector<float>& values) {
  if (values.empty()) return;
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  const float low = *lo, span = *hi - *lo;
  if (!(span > 0)) {
    std::fill(values.begin(), values.end(), 0.0f);
    return;
  }
  const float inv = 1.0f / span;
  for (auto& v : values) v = (v - low) * inv;
}

void add_curvature(ProcessedScan& scan, const CurvatureConfig& config,
                   const data::SensorModel& sensor) {
  if (config.method == CurvatureMethod::kExact) {
    scan.curvature = curvature_exact(scan.points, config.k);
  } else {
    const int bins =
        config.fast_azimuth_bins > 0 ? config.fast_azimuth_bins : sensor.azimuth_samples;
    scan.curvature =
        curvature_fast(scan.points, scan.beam_row, scan.beam_rows, config, bins, &scan.azimuth);
  }
  min_max_normalise(scan.curvature);
}

}  // namespace lidarpr::projection
