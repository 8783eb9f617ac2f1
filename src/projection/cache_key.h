#pragma once
/// \file
/// Cache keys: everything that changes a cached tensor, written out as canonical text and
/// hashed (XXH3-64). A changed config, sensor table, dataset or format version gives
/// another key, hence another file name: stale tensors are never served.

#include <cstdint>
#include <string>

#include "data/sensor_model.h"
#include "projection/projection_config.h"
#include "projection/types.h"

namespace lidarpr::projection {

/// Every preprocessing field, one "key: value" per line.
std::string canonical_text(const PreprocessConfig& config);
/// Every field of the section of `kind`.
std::string canonical_text(ProjectionKind kind, const ProjectionConfig& config);
std::string canonical_text(const data::SensorModel& sensor);

/// The key text of one cache file (format version, dataset identity, sequence, sensor,
/// preprocessing, the projection's section, dtype).
std::string cache_key_text(const std::string& dataset_identity, const std::string& sequence_id,
                           const data::SensorModel& sensor, const PreprocessConfig& preprocess,
                           ProjectionKind kind, const ProjectionConfig& projection,
                           CacheDtype dtype);

/// hex64 of the preprocessing and the section of `kind`: what shapes the tensors of that
/// projection, independent of the dataset, so descriptors of different sequences (a bank,
/// an online map) made with the same settings can be told apart from others.
std::string settings_hash(const PreprocessConfig& preprocess, const ProjectionConfig& projection,
                          ProjectionKind kind);

/// `projection` with only the section of `kind` enabled: what a describer of `kind`
/// projects, and cache settings that build exactly the file of `kind` (a cache file's key
/// depends on its own section alone).
ProjectionConfig only_enabled(ProjectionConfig projection, ProjectionKind kind);

/// checksum64 of the key text, never 0 (0 means "no expectation" to the reader).
std::uint64_t cache_key(const std::string& key_text);

}  // namespace lidarpr::projection
