#include "projection/sequence_source.h"

#include <algorithm>

#include "data/open_sequence.h"

namespace lidarpr::projection {

std::string cache_sequence_name(const data::Sequence& sequence) {
  std::string name = sequence.id();
  std::replace(name.begin(), name.end(), '/', '-');
  return name;
}

FrameSource frame_source(const data::Sequence& sequence) {
  FrameSource source;
  source.sequence_id = cache_sequence_name(sequence);
  source.dataset_identity = data::dataset_identity(sequence);
  source.sensor = sequence.sensor();
  source.frame_ids.reserve(sequence.size());
  for (const auto& frame : sequence.frames())
    source.frame_ids.push_back(std::to_string(frame.frame_id));
  source.load_scan = [&sequence](std::size_t i) { return sequence.load_scan(i); };
  return source;
}

}  // namespace lidarpr::projection
