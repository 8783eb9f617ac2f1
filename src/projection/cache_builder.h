#pragma once
/// \file
/// Building, verifying and opening the projection-tensor cache of one sequence.
/// The builder reads frames through FrameSource (a small interface, so any dataset
/// reader can feed it), runs the pipeline on `threads` threads and writes
/// <cache.root>/<sequence>/<projection>-<key>.lpc for each enabled projection.
///
/// Crash safety and resumption: records go into "<file>.partial" and the finished file is
/// renamed into place after fsync. A later build resumes a .partial with the same key
/// (only frames without a valid record are computed), and repairs a finished file whose
/// records are missing, corrupt or truncated away (it is moved back to .partial first).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/output_config.h"
#include "data/scan.h"
#include "data/sensor_model.h"
#include "projection/cache_file.h"
#include "projection/projection_config.h"
#include "projection/types.h"

namespace lidarpr::projection {

/// The frames of one sequence, as the cache needs them.
struct FrameSource {
  std::string sequence_id;       ///< Names the cache folder (a plain path component)
  std::string dataset_identity;  ///< Changes whenever the sequence's data change
  std::vector<std::string> frame_ids;
  /// Loads frame i (sensor frame). Called from several threads at once.
  std::function<data::Scan(std::size_t)> load_scan;
  data::SensorModel sensor;
};

/// Everything that defines a cache: the three config sections.
struct CacheSettings {
  PreprocessConfig preprocess;
  ProjectionConfig projection;
  CacheConfig cache;
};

/// The layout (shape, dtype, key, frame ids) the cache file of `kind` must have.
CacheLayout expected_layout(const FrameSource& source, const CacheSettings& settings,
                            ProjectionKind kind);

/// <root>/<sequence>/<projection>-<16 hex digits of the key>.lpc
std::filesystem::path cache_file_path(const FrameSource& source, const CacheSettings& settings,
                                      ProjectionKind kind);

struct CacheBuildReport {
  std::size_t frames = 0;    ///< Frames in the sequence
  std::size_t computed = 0;  ///< Frames loaded and projected by this build
  std::size_t reused = 0;    ///< Frames whose records were all valid already
  double seconds = 0;
  std::vector<std::filesystem::path> files;
  /// Per file (as `files`): indices of the frames whose projection is empty
  /// (ProjectionCache::is_blank).
  std::vector<std::vector<std::size_t>> blank_frames;
};

/// Builds (or resumes, or repairs) the cache files of every enabled projection. On an
/// error (e.g. an unreadable scan) the records written so far are kept in the .partial
/// files and the error propagates with the frame named.
CacheBuildReport build_cache(const FrameSource& source, const CacheSettings& settings,
                             ProgressMode progress = ProgressMode::kOff);

struct CacheFileStatus {
  ProjectionKind kind = ProjectionKind::kBev;
  std::filesystem::path path;
  bool exists = false;
  std::string problem;  ///< Why the file is unusable as a whole (empty when it opens)
  std::size_t valid = 0, missing = 0, corrupt = 0;
  std::vector<std::size_t> bad_frames;    ///< Indices of missing or corrupt records
  std::vector<std::size_t> blank_frames;  ///< Indices of valid records that are all zero
  bool ok() const { return exists && problem.empty() && missing == 0 && corrupt == 0; }
};

/// "3 of 100 frames project to an empty image (frame ids 000012, 000013, 000014)", the ids
/// of at most 10 frames shown: for the warnings and errors about blank records.
std::string describe_blank_frames(const std::vector<std::size_t>& blank,
                                  const std::vector<std::string>& frame_ids, std::size_t total);

/// Checks every record of every enabled projection's file against its checksum.
std::vector<CacheFileStatus> verify_cache(const FrameSource& source, const CacheSettings& settings);

/// Opens the cache of `kind` for reading, checking that it was built with this config
/// (throws lidarpr::Error for a missing or stale file).
ProjectionCache open_cache(const FrameSource& source, const CacheSettings& settings,
                           ProjectionKind kind);

}  // namespace lidarpr::projection
