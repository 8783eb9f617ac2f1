#include "projection/cache_builder.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <optional>

#include "core/checksum.h"
#include "core/error.h"
#include "core/file_lock.h"
#include "core/parallel_for.h"
#include "core/progress.h"
#include "core/run_directory.h"
#include "core/threads.h"
#include "projection/cache_key.h"
#include "projection/pipeline.h"
#include "projection/projector.h"

namespace lidarpr::projection {
namespace {

std::filesystem::path partial_path(const std::filesystem::path& path) {
  return std::filesystem::path(path.string() + ".partial");
}

void check_source(const FrameSource& source) {
  check_path_component(source.sequence_id, "sequence id");
  if (!source.load_scan) fail("cache: sequence '{}' has no scan loader", source.sequence_id);
  if (source.sensor.rings() < 1)
    fail("cache: sequence '{}': sensor model has no beams", source.sequence_id);
}

/// The statuses of every enabled projection's file when all of them are finished and
/// verify record by record, none of them under repair; nothing otherwise.
std::optional<std::vector<CacheFileStatus>> complete_files(const FrameSource& source,
                                                           const CacheSettings& settings) {
  auto statuses = verify_cache(source, settings);
  for (const auto& status : statuses) {
    if (!status.ok() || std::filesystem::exists(partial_path(status.path))) return std::nullopt;
  }
  return statuses;
}

}  // namespace

CacheLayout expected_layout(const FrameSource& source, const CacheSettings& settings,
                            ProjectionKind kind) {
  const auto spec = make_spec(kind, settings.projection, source.sensor.rings());
  CacheLayout layout;
  layout.dtype = settings.cache.dtype;
  layout.channels = static_cast<int>(spec.channels.size());
  layout.height = spec.height;
  layout.width = spec.width;
  layout.key_text =
      cache_key_text(source.dataset_identity, source.sequence_id, source.sensor,
                     settings.preprocess, kind, settings.projection, settings.cache.dtype);
  layout.key = cache_key(layout.key_text);
  layout.frame_ids = source.frame_ids;
  return layout;
}

std::filesystem::path cache_file_path(const FrameSource& source, const CacheSettings& settings,
                                      ProjectionKind kind) {
  check_path_component(source.sequence_id, "sequence id");
  const auto layout = expected_layout(source, settings, kind);
  return std::filesystem::path(settings.cache.root) / source.sequence_id /
         (projection_name(kind) + "-" + hex64(layout.key) + ".lpc");
}

CacheBuildReport build_cache(const FrameSource& source, const CacheSettings& settings,
                             ProgressMode progress) {
  check_source(source);
  const auto start = std::chrono::steady_clock::now();
  const ScanProjector pipeline(settings.preprocess, settings.projection, source.sensor);
  const auto& kinds = pipeline.kinds();
  const std::size_t frames = source.frame_ids.size();

  // One build per sequence folder at a time: a second `cache build` of the same config
  // waits here, then finds the first one's records valid and reuses them.
  const auto folder = std::filesystem::path(settings.cache.root) / source.sequence_id;
  std::filesystem::create_directories(folder);
  const FileLock build_lock(folder / ".build.lock", "cache " + source.sequence_id);

  CacheBuildReport report;
  report.frames = frames;
  // A complete cache is read in place: moving it through .partial, as a repair does,
  // would pull it from under a process that opened it after its own build (the other
  // workers of a data-parallel run).
  if (const auto complete = complete_files(source, settings)) {
    report.reused = frames;
    for (const auto& status : *complete) {
      report.files.push_back(status.path);
      report.blank_frames.push_back(status.blank_frames);
    }
    spdlog::info("cache {}: {} of {} frames already built, computing 0", source.sequence_id, frames,
                 frames);
    report.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return report;
  }
  std::vector<std::unique_ptr<CacheWriter>> writers;
  std::vector<std::filesystem::path> finals;
  for (const auto kind : kinds) {
    const auto path = cache_file_path(source, settings, kind);
    std::filesystem::create_directories(path.parent_path());
    const auto partial = partial_path(path);
    // A finished file is repaired through .partial, so that a crash mid-repair leaves
    // either the old finished file's records or a resumable partial file, never a
    // finished-looking file with unchecked records.
    if (std::filesystem::exists(path) && !std::filesystem::exists(partial)) {
      std::filesystem::rename(path, partial);
    }
    writers.push_back(
        std::make_unique<CacheWriter>(partial, expected_layout(source, settings, kind)));
    finals.push_back(path);
  }

  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < frames; ++i) {
    bool all_valid = true;
    for (const auto& writer : writers) all_valid = all_valid && writer->valid()[i];
    if (!all_valid) todo.push_back(i);
  }
  report.computed = todo.size();
  report.reused = frames - todo.size();
  if (report.reused > 0) {
    spdlog::info("cache {}: {} of {} frames already built, computing {}", source.sequence_id,
                 report.reused, frames, todo.size());
  }

  const int threads = static_cast<int>(std::min<std::size_t>(
      worker_count(settings.cache.threads), std::max<std::size_t>(todo.size(), 1)));
  ProgressBar bar("cache " + source.sequence_id, todo.size(), progress);
  // Records written before a failure are flushed all the same: a rerun reuses them.
  const auto flush_all = [&] {
    for (auto& writer : writers) writer->flush();
  };
  try {
    parallel_for(todo.size(), static_cast<unsigned>(threads), [&](std::size_t t) {
      const std::size_t i = todo[t];
      with_context(fmt::format("frame '{}' (index {}) of sequence '{}'", source.frame_ids[i], i,
                               source.sequence_id),
                   [&] {
                     const auto scan = source.load_scan(i);
                     const auto images = pipeline.project(pipeline.preprocess(scan));
                     for (std::size_t k = 0; k < writers.size(); ++k) {
                       if (!writers[k]->valid()[i]) writers[k]->write(i, images[k].data.data());
                     }
                   });
      bar.advance();
    });
  } catch (...) {
    flush_all();
    throw;
  }
  flush_all();
  bar.finish();

  for (std::size_t k = 0; k < writers.size(); ++k) {
    writers[k].reset();
    std::filesystem::rename(partial_path(finals[k]), finals[k]);
    report.files.push_back(finals[k]);
    report.blank_frames.push_back(ProjectionCache::open(finals[k]).blank_frames());
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

std::string describe_blank_frames(const std::vector<std::size_t>& blank,
                                  const std::vector<std::string>& frame_ids, std::size_t total) {
  constexpr std::size_t kShown = 10;
  std::vector<std::string> ids;
  for (std::size_t k = 0; k < blank.size() && k < kShown; ++k) {
    ids.push_back(blank[k] < frame_ids.size() ? frame_ids[blank[k]] : fmt::format("#{}", blank[k]));
  }
  return fmt::format(
      "{} of {} frames project to an empty image (frame ids {}{})", blank.size(), total,
      fmt::join(ids, ", "),
      blank.size() > kShown ? fmt::format(" and {} more", blank.size() - kShown) : std::string());
}

std::vector<CacheFileStatus> verify_cache(const FrameSource& source,
                                          const CacheSettings& settings) {
  check_source(source);
  std::vector<CacheFileStatus> statuses;
  for (const auto kind : enabled_projections(settings.projection)) {
    CacheFileStatus status;
    status.kind = kind;
    status.path = cache_file_path(source, settings, kind);
    status.exists = std::filesystem::exists(status.path);
    if (!status.exists) {
      status.problem = std::filesystem::exists(partial_path(status.path))
                           ? "build interrupted (.partial exists)"
                           : "not built";
      statuses.push_back(std::move(status));
      continue;
    }
    try {
      const auto layout = expected_layout(source, settings, kind);
      const auto cache = ProjectionCache::open(status.path, layout.key);
      if (cache.frame_ids() != layout.frame_ids) {
        fail("its frame ids differ from the sequence's ({} cached, {} now)", cache.size(),
             layout.frame_ids.size());
      }
      for (std::size_t i = 0; i < cache.size(); ++i) {
        switch (cache.check(i)) {
          case RecordState::kValid:
            ++status.valid;
            if (cache.is_blank(i)) status.blank_frames.push_back(i);
            break;
          case RecordState::kMissing:
            ++status.missing;
            status.bad_frames.push_back(i);
            break;
          case RecordState::kCorrupt:
            ++status.corrupt;
            status.bad_frames.push_back(i);
            break;
        }
      }
    } catch (const Error& e) {
      status.problem = e.what();
    }
    statuses.push_back(std::move(status));
  }
  return statuses;
}

ProjectionCache open_cache(const FrameSource& source, const CacheSettings& settings,
                           ProjectionKind kind) {
  const auto layout = expected_layout(source, settings, kind);
  auto cache = ProjectionCache::open(cache_file_path(source, settings, kind), layout.key);
  if (cache.frame_ids() != layout.frame_ids) {
    fail(
        "cache file {}: its frame ids differ from sequence '{}' ({} cached, {} now): rebuild it "
        "with "
        "`lidarpr cache build`",
        cache.path().string(), source.sequence_id, cache.size(), layout.frame_ids.size());
  }
  return cache;
}

}  // namespace lidarpr::projection
