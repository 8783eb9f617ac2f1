// The orientation of every view against the paper's formulas, on the real KITTI scans.
//
// The reference below is transcribed from the paper's text (Methods, "Projections") and its
// released code's formulas, not from lidarpr's projector:
//   BEV      row from -y, column from x, each scaled by the scan's min/max onto [0, size-1];
//   polar    row = r / r_max * (H-1), column = (theta - theta_min) / (theta_max - theta_min) *
//   (W-1); range    column u = 0.5 * (1 - atan2(y, x) / pi) * W, row = the beam nearest in
//   elevation; front    column u = (theta - a_min) / (a_max - a_min) * W for a_min <= theta <=
//   a_max and a
//            3-D range >= r_min, row = the beam nearest in elevation.
// Occupancy is compared (which pixels receive points); a mirrored projector would agree with
// the reference only on its symmetric part, which the IoU of the mirrored reference shows.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "data/scan_readers.h"
#include "data/sensor_model.h"
#include "projection/preprocess.h"
#include "projection/projector.h"
#include "projection_test_util.h"

namespace lidarpr::projection {
namespace {

struct Raster {
  int rows = 0, cols = 0;
  std::set<long> pixels;  ///< row * cols + col of every occupied pixel
};

int nearest_beam(double elevation_deg, std::vector<double> table_deg) {
  // The table sorted top-down (row 0 = the highest beam), as the paper's elevation tables.
  std::sort(table_deg.begin(), table_deg.end(), std::greater<double>());
  int best = 0;
  for (int row = 1; row < static_cast<int>(table_deg.size()); ++row) {
    if (std::abs(table_deg[static_cast<std::size_t>(row)] - elevation_deg) <
        std::abs(table_deg[static_cast<std::size_t>(best)] - elevation_deg)) {
      best = row;
    }
  }
  return best;
}

Raster paper_raster(const std::vector<data::Point>& points, ProjectionKind kind,
                    const ProjectionConfig& config, const data::SensorModel& sensor) {
  Raster out;
  std::vector<double> x, y, z;
  for (const auto& p : points) {
    x.push_back(p.x);
    y.push_back(p.y);
    z.push_back(p.z);
  }
  const std::size_t n = x.size();
  switch (kind) {
    case ProjectionKind::kBev: {
      out.rows = config.bev.height;
      out.cols = config.bev.width;
      std::vector<double> minus_y(n);
      for (std::size_t i = 0; i < n; ++i) minus_y[i] = -y[i];
      const auto [ry0, ry1] = std::minmax_element(minus_y.begin(), minus_y.end());
      const auto [cx0, cx1] = std::minmax_element(x.begin(), x.end());
      for (std::size_t i = 0; i < n; ++i) {
        const long row = static_cast<long>((minus_y[i] - *ry0) / (*ry1 - *ry0) * (out.rows - 1));
        const long col = static_cast<long>((x[i] - *cx0) / (*cx1 - *cx0) * (out.cols - 1));
        out.pixels.insert(row * out.cols + col);
      }
      break;
    }
    case ProjectionKind::kPolar: {
      out.rows = config.polar.height;
      out.cols = config.polar.width;
      std::vector<double> r(n), theta(n);
      for (std::size_t i = 0; i < n; ++i) {
        r[i] = std::sqrt(x[i] * x[i] + y[i] * y[i]);
        theta[i] = std::atan2(y[i], x[i]);
      }
      const double r_max = *std::max_element(r.begin(), r.end());
      const auto [t0, t1] = std::minmax_element(theta.begin(), theta.end());
      for (std::size_t i = 0; i < n; ++i) {
        const long row = static_cast<long>(r[i] / r_max * (out.rows - 1));
        const long col = static_cast<long>((theta[i] - *t0) / (*t1 - *t0) * (out.cols - 1));
        out.pixels.insert(row * out.cols + col);
      }
      break;
    }
    case ProjectionKind::kRange:
    case ProjectionKind::kFront: {
      const bool front = kind == ProjectionKind::kFront;
      out.rows = sensor.rings();
      out.cols = front ? config.front.native_width : config.range.native_width;
      const double a_min = config.front.fov_min_deg, a_max = config.front.fov_max_deg;
      for (std::size_t i = 0; i < n; ++i) {
        const double range = std::sqrt(x[i] * x[i] + y[i] * y[i] + z[i] * z[i]);
        const double theta = std::atan2(y[i], x[i]);
        const double theta_deg = theta * 180.0 / M_PI;
        long col = 0;
        if (front) {
          if (range < config.front.min_range || theta_deg < a_min || theta_deg > a_max) continue;
          col = static_cast<long>((theta_deg - a_min) / (a_max - a_min) * out.cols);
        } else {
          col = static_cast<long>(0.5 * (1.0 - theta / M_PI) * out.cols);
        }
        col = std::clamp(col, 0L, static_cast<long>(out.cols - 1));
        const long row =
            nearest_beam(std::asin(z[i] / range) * 180.0 / M_PI, sensor.elevations_deg);
        out.pixels.insert(row * out.cols + col);
      }
      break;
    }
  }
  return out;
}

Raster mirrored_left_right(const Raster& raster) {
  Raster out = raster;
  out.pixels.clear();
  for (const long q : raster.pixels) {
    const long row = q / raster.cols, col = q % raster.cols;
    out.pixels.insert(row * raster.cols + (raster.cols - 1 - col));
  }
  return out;
}

Raster mirrored_top_bottom(const Raster& raster) {
  Raster out = raster;
  out.pixels.clear();
  for (const long q : raster.pixels) {
    const long row = q / raster.cols, col = q % raster.cols;
    out.pixels.insert((raster.rows - 1 - row) * raster.cols + col);
  }
  return out;
}

double iou(const std::set<long>& a, const std::set<long>& b) {
  std::size_t common = 0;
  for (const long q : a) common += b.count(q);
  const std::size_t either = a.size() + b.size() - common;
  return either == 0 ? 1.0 : static_cast<double>(common) / static_cast<double>(either);
}

TEST(PaperOrientation, EveryViewMatchesThePapersFormulasOnRealKittiScans) {
  LIDARPR_REQUIRE_SHARED(shared);
  const auto files = test::kitti_scans(shared, 4);
  ASSERT_FALSE(files.empty()) << "../shared has no KITTI scans";
  const auto sensor = data::sensor_model_preset("hdl64e");
  ProjectionConfig config;  // the paper's sizes; front view [-45, 45] deg, r >= 2 m
  for (const auto& file : files) {
    const ProcessedScan scan =
        preprocess(data::read_kitti_scan(file), PreprocessConfig{}, sensor, false);
    ASSERT_GT(scan.size(), 10000u) << file;
    for (const auto kind : kAllProjections) {
      const std::string what = file.filename().string() + " " + projection_name(kind);
      const Projector projector(kind, config, sensor);
      const auto pixel_of_point = projector.pixels(scan);
      std::set<long> mine;
      for (const auto q : pixel_of_point) {
        if (q >= 0) mine.insert(q);
      }
      const Raster paper = paper_raster(scan.points, kind, config, sensor);
      ASSERT_GT(paper.pixels.size(), 500u) << what;
      EXPECT_GE(iou(mine, paper.pixels), 0.999) << what;
      // The check can tell the orientations apart: mirrored, the views disagree.
      EXPECT_LT(iou(mine, mirrored_left_right(paper).pixels), 0.9) << what << " mirrored";
      if (kind == ProjectionKind::kBev || kind == ProjectionKind::kPolar) {
        EXPECT_LT(iou(mine, mirrored_top_bottom(paper).pixels), 0.9) << what << " flipped";
      }
    }
  }
}

}  // namespace
}  // namespace lidarpr::projection
