#include <fmt/format.h>

#include "core/error.h"
#include "projection/types.h"

namespace lidarpr::projection {

std::string projection_name(ProjectionKind kind) {
  switch (kind) {
    case ProjectionKind::kBev:
      return "bev";
    case ProjectionKind::kPolar:
      return "polar";
    case ProjectionKind::kRange:
      return "range";
    case ProjectionKind::kFront:
      return "front";
  }
  LIDARPR_CHECK(false, "unknown projection kind {}", static_cast<int>(kind));
}

ProjectionKind parse_projection(const std::string& name) {
  for (const auto kind : kAllProjections) {
    if (projection_name(kind) == name) return kind;
  }
  fail("unknown projection '{}' (expected one of: bev, polar, range, front)", name);
}

std::vector<std::string> channel_names() {
  return {"z", "range", "intensity", "curvature", "density"};
}

std::string channel_name(Channel channel) {
  switch (channel) {
    case Channel::kZ:
      return "z";
    case Channel::kRange:
      return "range";
    case Channel::kIntensity:
      return "intensity";
    case Channel::kCurvature:
      return "curvature";
    case Channel::kDensity:
      return "density";
  }
  LIDARPR_CHECK(false, "unknown channel {}", static_cast<int>(channel));
}

Channel parse_channel(const std::string& name) {
  for (const auto channel : {Channel::kZ, Channel::kRange, Channel::kIntensity, Channel::kCurvature,
                             Channel::kDensity}) {
    if (channel_name(channel) == name) return channel;
  }
  fail("unknown channel '{}' (expected one of: {})", name, fmt::join(channel_names(), ", "));
}

}  // namespace lidarpr::projection
