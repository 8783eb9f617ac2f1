#pragma once
/// \file
/// What a recording (dataset.format rosbag) holds, for `lidarpr dataset info`: every
/// topic with its type, message count, rate and time range, whether lidarpr reads it or
/// not, so a user sees which topics to name in dataset.topics.

#include <cstdint>
#include <string>
#include <vector>

#include "data/dataset_config.h"

namespace lidarpr::data {

struct RecordedTopic {
  std::string name;
  std::string type;
  std::string encoding;  ///< "ros1", "cdr" or what an MCAP channel says
  std::uint64_t messages = 0;
  double first_s = 0;  ///< log time of the first message [s since the UNIX epoch]
  double last_s = 0;
  /// Messages per second over the topic's time range; 0 with fewer than two messages.
  double rate_hz = 0;
};

struct RecordingSummary {
  std::string path;
  std::string container;  ///< "ROS 1 bag", "MCAP", "ROS 2 sqlite3 bag"
  std::vector<RecordedTopic> topics;
};

/// Opens the recording of sequence `name` (as open_sequence finds it under dataset.root)
/// and lists its topics, reading the container's index only. Throws lidarpr::Error as
/// open_sequence does for a missing or bad recording, and in a build without
/// LIDARPR_WITH_ROSBAG.
RecordingSummary summarise_recording(const DatasetConfig& config, const std::string& name);

}  // namespace lidarpr::data
