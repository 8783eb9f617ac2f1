#include <fmt/format.h>

#include "core/error.h"
#include "projection/types.h"

namespace lidarpr::projection {

std::string projection_name(ProjectionKind kind) {
  return projection_kind_names().name(kind);
}

ProjectionKind parse_projection(const std::string& name) {
  return projection_kind_names().parse(name, "projection");
}

std::vector<std::string> channel_names() {
  return channel_kind_names().names();
}

std::string channel_name(Channel channel) {
  return channel_kind_names().name(channel);
}

Channel parse_channel(const std::string& name) {
  return channel_kind_names().parse(name, "channel");
}

}  // namespace lidarpr::projection
