#pragma once
/// \file
/// The cache's FrameSource view of a dataset Sequence (data module), for the CLI, the
/// trainer and the evaluator: open_cache(frame_source(sequence), settings, kind).

#include "data/sequence.h"
#include "projection/cache_builder.h"

namespace lidarpr::projection {

/// Frame ids, thread-safe loader and sensor of `sequence`, identity from
/// data::dataset_identity. The sequence must outlive the returned source.
FrameSource frame_source(const data::Sequence& sequence);

/// The cache folder name of a sequence: its id with '/' replaced by '-' ("kitti-00").
std::string cache_sequence_name(const data::Sequence& sequence);

}  // namespace lidarpr::projection
