#include "train/curves.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#if LIDARPR_HAVE_OPENCV
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#endif

#include "core/atomic_file.h"
#include "core/build_features.h"
#include "core/error.h"

namespace lidarpr::train {

#if LIDARPR_HAVE_OPENCV
namespace {

constexpr int kPanelWidth = 480;
constexpr int kPanelHeight = 360;
constexpr int kMargin = 50;

const cv::Scalar kColours[] = {cv::Scalar(200, 120, 40), cv::Scalar(40, 40, 220),
                               cv::Scalar(40, 160, 40), cv::Scalar(160, 40, 160)};

/// The x title centred under the plot area, the y title turned upright along its left side.
void draw_axis_titles(cv::Mat& canvas, const cv::Rect& area, const CurvePanel& panel) {
  constexpr double kScale = 0.45;
  const cv::Scalar colour(0, 0, 0);
  int baseline = 0;
  if (!panel.x_label.empty()) {
    const cv::Size size =
        cv::getTextSize(panel.x_label, cv::FONT_HERSHEY_SIMPLEX, kScale, 1, &baseline);
    cv::putText(canvas, panel.x_label,
                {area.x + (area.width - size.width) / 2, area.y + area.height + 36},
                cv::FONT_HERSHEY_SIMPLEX, kScale, colour, 1, cv::LINE_AA);
  }
  if (!panel.y_label.empty()) {
    const cv::Size size =
        cv::getTextSize(panel.y_label, cv::FONT_HERSHEY_SIMPLEX, kScale, 1, &baseline);
    cv::Mat strip(size.height + baseline + 4, size.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::putText(strip, panel.y_label, {2, size.height + 2}, cv::FONT_HERSHEY_SIMPLEX, kScale,
                colour, 1, cv::LINE_AA);
    cv::Mat upright;
    cv::rotate(strip, upright, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int top = area.y + (area.height - upright.rows) / 2;
    const int left = area.x - upright.cols - 22;
    if (top >= 0 && left >= 0 && top + upright.rows <= canvas.rows) {
      upright.copyTo(canvas(cv::Rect(left, top, upright.cols, upright.rows)));
    }
  }
}

void draw_panel(cv::Mat& canvas, int x0, const CurvePanel& panel) {
  double x_min = std::numeric_limits<double>::infinity(), x_max = -x_min;
  double y_min = x_min, y_max = -x_min;
  for (const auto& curve : panel.curves) {
    for (std::size_t i = 0; i < curve.x.size() && i < curve.y.size(); ++i) {
      if (!std::isfinite(curve.y[i]) || !std::isfinite(curve.x[i])) continue;
      x_min = std::min(x_min, curve.x[i]);
      x_max = std::max(x_max, curve.x[i]);
      y_min = std::min(y_min, curve.y[i]);
      y_max = std::max(y_max, curve.y[i]);
    }
  }
  const cv::Rect area(x0 + kMargin, kMargin, kPanelWidth - 2 * kMargin + 20,
                      kPanelHeight - 2 * kMargin);
  cv::rectangle(canvas, area, cv::Scalar(0, 0, 0), 1);
  cv::putText(canvas, panel.title, {x0 + kMargin, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.55,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  if (!std::isfinite(x_min)) return;
  if (x_max <= x_min) x_max = x_min + 1.0;
  if (y_max <= y_min) {
    y_min -= 0.5;
    y_max += 0.5;
  }
  const auto to_pixel = [&](double x, double y) {
    return cv::Point(
        area.x + static_cast<int>(std::lround((x - x_min) / (x_max - x_min) * area.width)),
        area.y + area.height -
            static_cast<int>(std::lround((y - y_min) / (y_max - y_min) * area.height)));
  };
  const auto label = [&](const std::string& text, cv::Point at) {
    cv::putText(canvas, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(60, 60, 60), 1,
                cv::LINE_AA);
  };
  label(fmt::format("{:.3g}", y_max), {x0 + 4, area.y + 10});
  label(fmt::format("{:.3g}", y_min), {x0 + 4, area.y + area.height});
  label(fmt::format("{:.4g}", x_min), {area.x, area.y + area.height + 16});
  label(fmt::format("{:.4g}", x_max), {area.x + area.width - 30, area.y + area.height + 16});
  draw_axis_titles(canvas, area, panel);
  for (std::size_t c = 0; c < panel.curves.size(); ++c) {
    const auto& curve = panel.curves[c];
    const cv::Scalar colour = kColours[c % 4];
    std::vector<cv::Point> points;
    for (std::size_t i = 0; i < curve.x.size() && i < curve.y.size(); ++i) {
      if (std::isfinite(curve.y[i]) && std::isfinite(curve.x[i]))
        points.push_back(to_pixel(curve.x[i], curve.y[i]));
    }
    if (points.size() == 1) cv::circle(canvas, points[0], 3, colour, cv::FILLED, cv::LINE_AA);
    if (points.size() > 1) cv::polylines(canvas, points, false, colour, 1, cv::LINE_AA);
    cv::putText(canvas, curve.label, {area.x + 8, area.y + 16 + 16 * static_cast<int>(c)},
                cv::FONT_HERSHEY_SIMPLEX, 0.45, colour, 1, cv::LINE_AA);
  }
}

}  // namespace

#endif

std::vector<double> moving_average(const std::vector<double>& values, std::size_t window) {
  std::vector<double> out(values.size());
  double sum = 0.0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    sum += values[i];
    if (i >= window) sum -= values[i - window];
    out[i] = sum / static_cast<double>(std::min(i + 1, window));
  }
  return out;
}

void write_curves_png(const std::filesystem::path& path, const std::vector<CurvePanel>& panels) {
  LIDARPR_CHECK(!panels.empty(), "no panels");
#if !LIDARPR_HAVE_OPENCV
  (void)path;  // the same figures are in steps.csv and epochs.csv
  build::warn_once_without("OpenCV", "training curves (curves.png)");
#else
  cv::Mat canvas(kPanelHeight, kPanelWidth * static_cast<int>(panels.size()), CV_8UC3,
                 cv::Scalar(255, 255, 255));
  for (std::size_t p = 0; p < panels.size(); ++p)
    draw_panel(canvas, static_cast<int>(p) * kPanelWidth, panels[p]);
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", canvas, png))
    fail("cannot encode the training curves for {}", path.string());
  atomic_write_file(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
#endif
}

}  // namespace lidarpr::train
