#include "rosbag/recording.h"

#include <fmt/format.h>

#include "core/error.h"

namespace lidarpr::rosbag {

std::string message_type_name(std::string_view type) {
  // ROS 2 spells a type package/msg/Name (IDL's namespace); ROS 1 package/Name.
  const auto first = type.find('/');
  if (first != std::string_view::npos && type.substr(first, 5) == "/msg/") {
    return fmt::format("{}/{}", type.substr(0, first), type.substr(first + 5));
  }
  return std::string(type);
}

void Recording::read_prefix(const MessageRef& message, std::size_t max_bytes,
                            std::vector<std::uint8_t>& out) const {
  read(message, out);
  if (out.size() > max_bytes) out.resize(max_bytes);
}

std::string Recording::topic_list() const {
  std::vector<std::string> listed;
  listed.reserve(topics_.size());
  for (const auto& topic : topics_)
    listed.push_back(fmt::format("{} ({})", topic.name, topic.type));
  return listed.empty() ? std::string("none") : fmt::format("{}", fmt::join(listed, ", "));
}

std::uint32_t Recording::topic_index(std::string_view name) const {
  for (std::size_t i = 0; i < topics_.size(); ++i) {
    if (topics_[i].name == name) return static_cast<std::uint32_t>(i);
  }
  fail("{} ({}) has no topic '{}'; its topics: {}", path_.string(), container(), name,
       topic_list());
}

}  // namespace lidarpr::rosbag
