#include "sim/preview.h"

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"

namespace lidarpr::sim {
namespace {

void write_png(const std::filesystem::path& path, const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) fail("cannot encode PNG '{}'", path.string());
  atomic_write_file(path,
                    std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace

void write_bev_png(const std::filesystem::path& path, const data::Scan& scan, double extent,
                   int pixels) {
  cv::Mat gray(pixels, pixels, CV_8UC1, cv::Scalar(0));
  const double scale = pixels / (2 * extent);
  for (const auto& p : scan.points) {
    const int col = static_cast<int>((extent - p.y) * scale);  // x forward = up, y left = left
    const int row = static_cast<int>((extent - p.x) * scale);
    if (row < 0 || col < 0 || row >= pixels || col >= pixels) continue;
    const auto value = static_cast<unsigned char>(std::min(255.0, 60.0 + 400.0 * p.intensity));
    auto& pixel = gray.at<unsigned char>(row, col);
    pixel = std::max(pixel, value);
  }
  cv::Mat color;
  cv::applyColorMap(gray, color, cv::COLORMAP_INFERNO);
  color.setTo(cv::Scalar(0, 0, 0), gray == 0);
  write_png(path, color);
}

void write_range_png(const std::filesystem::path& path, const data::Scan& scan,
                     const data::SensorModel& sensor, int columns, int row_scale) {
  if (!scan.has_ring()) fail("range preview '{}' needs a ring per point", path.string());
  const auto order = sensor.rows_top_down();
  std::vector<int> row_of(order.size());
  for (std::size_t r = 0; r < order.size(); ++r)
    row_of[static_cast<std::size_t>(order[r])] = static_cast<int>(r);
  cv::Mat gray(static_cast<int>(order.size()), columns, CV_8UC1, cv::Scalar(0));
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const auto& p = scan.points[i];
    const double range = std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
    const double azimuth = std::atan2(p.y, p.x);  // column 0 = behind, centre = forward
    const int col =
        std::clamp(static_cast<int>((0.5 - azimuth / (2 * M_PI)) * columns), 0, columns - 1);
    if (scan.ring[i] >= row_of.size()) continue;
    const auto value = static_cast<unsigned char>(
        std::clamp(255.0 * (1.0 - std::log(range) / std::log(sensor.max_range)), 1.0, 255.0));
    gray.at<unsigned char>(row_of[scan.ring[i]], columns - 1 - col) = value;
  }
  cv::Mat tall, color;
  cv::resize(gray, tall, cv::Size(columns, gray.rows * row_scale), 0, 0, cv::INTER_NEAREST);
  cv::applyColorMap(tall, color, cv::COLORMAP_JET);
  color.setTo(cv::Scalar(0, 0, 0), tall == 0);
  write_png(path, color);
}

}  // namespace lidarpr::sim
