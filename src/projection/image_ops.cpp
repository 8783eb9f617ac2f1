// Image operations on projection tensors; resizing and BEV rotation use OpenCV.
#include <cmath>
#if LIDARPR_HAVE_OPENCV
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#endif

#include "core/build_features.h"
#include "core/error.h"
#include "projection/projector.h"

namespace lidarpr::projection {

Image resize_image(const Image& image, int height, int width) {
  if (height < 1 || width < 1) fail("resize: target size must be >= 1x1, got {}x{}", height, width);
  Image out(image.channels, height, width);
  if (image.height < 1 || image.width < 1) return out;
#if !LIDARPR_HAVE_OPENCV
  build::fail_without("OpenCV",
                      fmt::format("resizing a projection from its native {}x{} grid to {}x{}",
                                  image.height, image.width, height, width),
                      "set the projection's height and width to its native grid, or build "
                      "with OpenCV");
#else
  for (int c = 0; c < image.channels; ++c) {
    const cv::Mat src(image.height, image.width, CV_32F, const_cast<float*>(image.plane(c)));
    cv::Mat dst(height, width, CV_32F, out.plane(c));
    cv::resize(src, dst, cv::Size(width, height), 0, 0, cv::INTER_LINEAR);
    LIDARPR_CHECK(dst.data == reinterpret_cast<uchar*>(out.plane(c)),
                  "cv::resize reallocated its output");
  }
  return out;
#endif
}

Image roll_columns(const Image& image, int shift) {
  Image out(image.channels, image.height, image.width);
  const int W = image.width;
  if (W == 0) return out;
  const int s = ((shift % W) + W) % W;
  for (int c = 0; c < image.channels; ++c) {
    for (int y = 0; y < image.height; ++y) {
      const float* in = image.plane(c) + static_cast<std::size_t>(y) * static_cast<std::size_t>(W);
      float* o = out.plane(c) + static_cast<std::size_t>(y) * static_cast<std::size_t>(W);
      for (int x = 0; x < W; ++x) o[(x + s) % W] = in[x];
    }
  }
  return out;
}

Image rotate_projected(const Image& image, const ProjectionSpec& spec, double yaw_rad) {
  const double columns = yaw_rad * image.width / (2.0 * M_PI);
  switch (spec.kind) {
    case ProjectionKind::kRange:
      return roll_columns(image, -static_cast<int>(std::lround(columns)));
    case ProjectionKind::kPolar:
      if (spec.extent != Extent::kFixed) break;
      return roll_columns(image, static_cast<int>(std::lround(columns)));
    case ProjectionKind::kBev: {
      if (spec.extent != Extent::kFixed) break;
#if !LIDARPR_HAVE_OPENCV
      build::fail_without("OpenCV", "rotating a fixed-extent BEV image (train.augment.rotation)",
                          "set train.augment.rotation: false, or build with OpenCV");
#else
      // Columns run along +x and rows along -y, so a counter-clockwise yaw in the sensor
      // frame is counter-clockwise on screen: OpenCV's positive angle.
      const cv::Point2f centre(static_cast<float>(image.width) / 2.0f,
                               static_cast<float>(image.height) / 2.0f);
      // Pixel centres sit at +0.5; the sensor is the corner at (W/2, H/2).
      const cv::Mat rotation =
          cv::getRotationMatrix2D(centre - cv::Point2f(0.5f, 0.5f), yaw_rad * 180.0 / M_PI, 1.0);
      Image out(image.channels, image.height, image.width);
      for (int c = 0; c < image.channels; ++c) {
        const cv::Mat src(image.height, image.width, CV_32F, const_cast<float*>(image.plane(c)));
        cv::Mat dst(image.height, image.width, CV_32F, out.plane(c));
        cv::warpAffine(src, dst, rotation, dst.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
      }
      return out;
#endif
    }
    case ProjectionKind::kFront:
      break;
  }
  fail(
      "projection.{}: a projected {} image cannot be rotated in place (needs a fixed extent "
      "for bev/polar; the front view's azimuth window moves): re-project the scan with "
      "Projector::project(scan, yaw)",
      projection_name(spec.kind), spec.extent == Extent::kFixed ? "fixed-extent" : "per-scan");
}

}  // namespace lidarpr::projection
