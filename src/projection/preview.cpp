#include "projection/preview.h"

#include <algorithm>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "core/atomic_file.h"
#include "core/error.h"

namespace lidarpr::projection {
namespace {

constexpr int kLabel = 22;  // label band height [px]
constexpr int kGap = 8;     // space between tiles [px]

cv::Mat to_u8(const Image& image, int c) {
  const cv::Mat plane(image.height, image.width, CV_32F, const_cast<float*>(image.plane(c)));
  cv::Mat out;
  plane.convertTo(out, CV_8U, 255.0);
  return out;
}

cv::Mat composite(const Image& image) {
  if (image.channels == 1) {
    cv::Mat grey = to_u8(image, 0), bgr;
    cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
    return bgr;
  }
  std::vector<cv::Mat> bgr(3, cv::Mat::zeros(image.height, image.width, CV_8U));
  for (int c = 0; c < std::min(3, image.channels); ++c)
    bgr[static_cast<std::size_t>(2 - c)] = to_u8(image, c);
  cv::Mat out;
  cv::merge(bgr, out);
  return out;
}

}  // namespace

void write_preview_png(const std::vector<PreviewTile>& tiles, const std::filesystem::path& path) {
  if (tiles.empty()) fail("preview: nothing to draw");
  // One row per projection: its channels, then the composite.
  std::vector<std::vector<std::pair<std::string, cv::Mat>>> rows;
  int width = 0, height = 0;
  for (const auto& tile : tiles) {
    std::vector<std::pair<std::string, cv::Mat>> row;
    const std::string name = projection_name(tile.spec.kind);
    for (int c = 0; c < tile.image.channels; ++c) {
      cv::Mat bgr;
      cv::cvtColor(to_u8(tile.image, c), bgr, cv::COLOR_GRAY2BGR);
      row.emplace_back(name + ": " + channel_name(tile.spec.channels[static_cast<std::size_t>(c)]),
                       bgr);
    }
    row.emplace_back(name + ": composite", composite(tile.image));
    int row_width = kGap, row_height = 0;
    for (const auto& [label, mat] : row) {
      row_width += mat.cols + kGap;
      row_height = std::max(row_height, mat.rows);
    }
    width = std::max(width, row_width);
    height += kLabel + row_height + kGap;
    rows.push_back(std::move(row));
  }
  cv::Mat canvas(height + kGap, width, CV_8UC3, cv::Scalar(40, 40, 40));
  int y = kGap;
  for (const auto& row : rows) {
    int x = kGap, row_height = 0;
    for (const auto& [label, mat] : row) {
      cv::putText(canvas, label, cv::Point(x, y + kLabel - 7), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                  cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
      mat.copyTo(canvas(cv::Rect(x, y + kLabel, mat.cols, mat.rows)));
      x += mat.cols + kGap;
      row_height = std::max(row_height, mat.rows);
    }
    y += kLabel + row_height + kGap;
  }
  std::vector<uchar> png;
  if (!cv::imencode(".png", canvas, png))
    fail("preview: OpenCV could not encode {} as PNG", path.string());
  atomic_write_file(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace lidarpr::projection
