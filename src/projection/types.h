#pragma once
/// \file
/// Value types of the projection module: a preprocessed scan and a projection image.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "data/scan.h"

namespace lidarpr::projection {

/// The paper's four 2-D projections.
enum class ProjectionKind { kBev, kPolar, kRange, kFront };
inline constexpr std::array<ProjectionKind, 4> kAllProjections = {
    ProjectionKind::kBev, ProjectionKind::kPolar, ProjectionKind::kRange, ProjectionKind::kFront};

/// The projections' names: "bev", "polar", "range", "front". Inline, as every name table:
/// the config schemas read it without linking this module.
inline const EnumNames<ProjectionKind>& projection_kind_names() {
  static const EnumNames<ProjectionKind> names{{ProjectionKind::kBev, "bev"},
                                               {ProjectionKind::kPolar, "polar"},
                                               {ProjectionKind::kRange, "range"},
                                               {ProjectionKind::kFront, "front"}};
  return names;
}
std::string projection_name(ProjectionKind kind);
/// Inverse of projection_name; throws lidarpr::Error listing the valid names.
ProjectionKind parse_projection(const std::string& name);

/// Per-pixel quantities a projection can carry.
enum class Channel { kZ, kRange, kIntensity, kCurvature, kDensity };
/// The channels' names: "z", "range", "intensity", "curvature", "density".
inline const EnumNames<Channel>& channel_kind_names() {
  static const EnumNames<Channel> names{{Channel::kZ, "z"},
                                        {Channel::kRange, "range"},
                                        {Channel::kIntensity, "intensity"},
                                        {Channel::kCurvature, "curvature"},
                                        {Channel::kDensity, "density"}};
  return names;
}
std::string channel_name(Channel channel);
/// Inverse of channel_name; throws lidarpr::Error listing the valid names.
Channel parse_channel(const std::string& name);
std::vector<std::string> channel_names();

/// A scan after preprocessing, in the sensor frame. All per-point arrays have points.size()
/// entries, except `curvature`, which is empty when no enabled projection uses it.
struct ProcessedScan {
  std::vector<data::Point> points;
  std::vector<float> range;             ///< 3-D range sqrt(x^2 + y^2 + z^2) [m]
  std::vector<std::uint16_t> beam_row;  ///< Beam row, 0 = highest beam (see preprocess.h)
  int beam_rows = 0;                    ///< Number of beam rows
  std::vector<float> curvature;         ///< Min-max normalised curvature in [0, 1]
  /// atan2(y, x) [rad] and atan2(z, sqrt(x^2 + y^2)) [deg] per point, computed once for the
  /// polar, range and front views and the fast curvature grid (see compute_angles); empty
  /// when not computed, then each user computes its own.
  std::vector<double> azimuth;
  std::vector<double> elevation_deg;
  float max_range = 0;  ///< Largest `range` of the scan [m] (0 when empty)

  std::size_t size() const { return points.size(); }
};

/// A projection tensor [C, H, W] float32, values in [0, 1], empty pixels 0. Element
/// (c, y, x) is data[(c * height + y) * width + x]; row 0 is the top of the image.
struct Image {
  int channels = 0;
  int height = 0;
  int width = 0;
  std::vector<float> data;

  Image() = default;
  Image(int c, int h, int w)
      : channels(c),
        height(h),
        width(w),
        data(
            static_cast<std::size_t>(c) * static_cast<std::size_t>(h) * static_cast<std::size_t>(w),
            0.0f) {}

  std::size_t plane_size() const {
    return static_cast<std::size_t>(height) * static_cast<std::size_t>(width);
  }
  float* plane(int c) { return data.data() + static_cast<std::size_t>(c) * plane_size(); }
  const float* plane(int c) const {
    return data.data() + static_cast<std::size_t>(c) * plane_size();
  }
  float& at(int c, int y, int x) {
    return plane(c)[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                    static_cast<std::size_t>(x)];
  }
  float at(int c, int y, int x) const {
    return plane(c)[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                    static_cast<std::size_t>(x)];
  }
};

}  // namespace lidarpr::projection
