#include "experiment/training_data.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <vector>

#include "core/error.h"
#include "data/open_sequence.h"
#include "projection/cache_builder.h"
#include "projection/sequence_source.h"
#include "projection/types.h"

namespace lidarpr::experiment {

OpenedSequence open_for_training(const ExperimentConfig& config, const std::string& name,
                                 std::int64_t frames, const std::string& projection) {
  OpenedSequence opened;
  opened.sequence = data::open_sequence(config.dataset, name);
  opened.sequence->require_poses("training (positives and negatives come from the poses)");
  std::size_t count = opened.sequence->size();
  if (frames > 0) {
    if (static_cast<std::size_t>(frames) > count) {
      fail("train.data.frames = {} but sequence {} has {} frames (after dataset.selection)", frames,
           opened.sequence->id(), count);
    }
    count = static_cast<std::size_t>(frames);
  }
  opened.frames = data::frame_set_of(*opened.sequence);
  opened.frames.positions.resize(count);
  opened.frames.times.resize(count);
  opened.frames.frame_ids.resize(count);
  opened.frames.headings.resize(count);

  const auto& projection_name = projection;
  const auto kind = projection::parse_projection(projection_name);
  const projection::CacheSettings settings{config.preprocess, config.projection, config.cache};
  auto cache = with_context(fmt::format("opening the {} cache of {} "
                                        "(build it with `lidarpr cache build`)",
                                        projection_name, opened.sequence->id()),
                            [&] {
                              return projection::open_cache(
                                  projection::frame_source(*opened.sequence), settings, kind);
                            });
  const auto blank = cache.blank_frames(count);
  const std::string blank_text =
      blank.empty() ? "" : projection::describe_blank_frames(blank, cache.frame_ids(), count);
  if (!blank.empty() && config.train.data.blank_frames == train::BlankFrames::kRefuse) {
    fail(
        "cannot train on sequence {} ({} cache {}): {}; a blank image teaches nothing and makes "
        "every tuple with it ambiguous: fix preprocess.roi or the scans, leave those frames "
        "out with dataset.selection (`lidarpr cache verify` lists them), or set "
        "train.data.blank_frames: skip",
        opened.sequence->id(), projection_name, cache.path().string(), blank_text);
  }
  const std::string cache_path = cache.path().string();
  opened.source = std::make_unique<train::CacheFrameSource>(std::move(cache), kind, settings,
                                                            *opened.sequence, count);
  if (!blank.empty()) {
    spdlog::warn("{} ({} cache {}): {}; left out of training (train.data.blank_frames: skip)",
                 opened.sequence->id(), projection_name, cache_path, blank_text);
    std::vector<bool> is_blank(count, false);
    for (std::size_t i : blank) is_blank[i] = true;
    std::vector<std::size_t> rows;
    for (std::size_t i = 0; i < count; ++i) {
      if (!is_blank[i]) rows.push_back(i);
    }
    opened.frames = train::select_frames(opened.frames, rows);
    opened.kept = std::make_unique<train::SubsetFrameSource>(*opened.source, std::move(rows));
  }
  return opened;
}

}  // namespace lidarpr::experiment
