// `lidarpr cache build|verify|preview <config>`: the projection-tensor cache of the
// dataset's sequences (sections `dataset`, `preprocess`, `projection`, `cache`).

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <memory>
#include <string>
#include <vector>

#include "apps/lidarpr/commands.h"
#include "core/error.h"
#include "data/open_sequence.h"
#include "experiment/stages.h"
#include "projection/cache_builder.h"
#include "projection/pipeline.h"
#include "projection/preview.h"
#include "projection/sequence_source.h"

namespace lidarpr::app {
namespace {

struct CacheOptions {
  std::vector<std::string> sequences;  // empty = every sequence of dataset.sequences
  std::int64_t frame = 0;              // preview: frame id
  std::string out;                     // preview: PNG path
};

std::vector<std::string> sequences_of(const ExperimentConfig& config, const CacheOptions& options) {
  const auto& names = options.sequences.empty() ? config.dataset.sequences : options.sequences;
  if (names.empty())
    fail("dataset.sequences is empty: name the sequences to cache (or pass --sequence)");
  return names;
}

void build(const ConfigArguments& arguments, const CacheOptions& options) {
  const auto config = load_config(arguments).config;
  experiment::build_caches(config, sequences_of(config, options));
}

void verify(const ConfigArguments& arguments, const CacheOptions& options) {
  const auto config = load_config(arguments).config;
  std::size_t bad_files = 0, blank_files = 0;
  for (const auto& [sequence, status, frame_ids] :
       experiment::verify_caches(config, sequences_of(config, options))) {
    const std::string label =
        fmt::format("{} {}", sequence, projection::projection_name(status.kind));
    if (status.ok()) {
      fmt::print("ok       {}: {} frames  {}\n", label, status.valid, status.path.string());
      if (!status.blank_frames.empty()) {
        ++blank_files;
        fmt::print("  warning: {}\n",
                   projection::describe_blank_frames(status.blank_frames, frame_ids, status.valid));
      }
      continue;
    }
    ++bad_files;
    if (!status.problem.empty()) {
      fmt::print("BAD      {}: {}  {}\n", label, status.problem, status.path.string());
    } else {
      std::vector<std::size_t> shown(
          status.bad_frames.begin(),
          status.bad_frames.begin() +
              static_cast<std::ptrdiff_t>(std::min<std::size_t>(status.bad_frames.size(), 10)));
      fmt::print("BAD      {}: {} valid, {} missing, {} corrupt (indices {}{})  {}\n", label,
                 status.valid, status.missing, status.corrupt, fmt::join(shown, ", "),
                 status.bad_frames.size() > 10 ? ", ..." : "", status.path.string());
    }
  }
  if (bad_files > 0)
    fail("{} cache file(s) are missing or damaged: run `lidarpr cache build` to (re)build them",
         bad_files);
  if (blank_files > 0) {
    spdlog::warn("{} cache file(s) hold empty projections (listed above): training refuses them",
                 blank_files);
  }
}

void preview(const ConfigArguments& arguments, const CacheOptions& options) {
  const auto config = load_config(arguments).config;
  const auto names = sequences_of(config, options);
  const auto sequence = data::open_sequence(config.dataset, names.front());
  std::size_t index = sequence->size();
  for (std::size_t i = 0; i < sequence->size(); ++i) {
    if (sequence->frame(i).frame_id == options.frame) index = i;
  }
  if (index == sequence->size()) {
    fail("--frame {}: sequence {} has no frame with this id (its {} frames run from id {} to {})",
         options.frame, sequence->id(), sequence->size(),
         sequence->empty() ? 0 : sequence->frames().front().frame_id,
         sequence->empty() ? 0 : sequence->frames().back().frame_id);
  }
  const projection::ScanProjector pipeline(config.preprocess, config.projection,
                                           sequence->sensor());
  const auto images = pipeline.project(sequence->load_scan(index));
  std::vector<projection::PreviewTile> tiles;
  for (std::size_t k = 0; k < images.size(); ++k) {
    tiles.push_back({pipeline.projector(pipeline.kinds()[k]).spec(), images[k]});
  }
  projection::write_preview_png(tiles, options.out);
  spdlog::info("wrote {} ({} frame {})", options.out, sequence->id(), options.frame);
}

}  // namespace

void register_cache_commands(CLI::App& app) {
  auto* cache = app.add_subcommand("cache", "Projection-tensor cache: build, verify, preview");
  cache->require_subcommand(1);
  const auto add_sequences = [](CLI::App* command, const std::shared_ptr<CacheOptions>& options) {
    command->add_option("--sequence", options->sequences,
                        "Sequence name(s) of the dataset (default: dataset.sequences)");
  };

  auto* build_cmd = cache->add_subcommand(
      "build", "Build, resume or repair the cache of every sequence (progress bar)");
  auto build_args = add_config_arguments(*build_cmd, true);
  auto build_options = std::make_shared<CacheOptions>();
  add_sequences(build_cmd, build_options);
  build_cmd->callback([build_args, build_options] { build(*build_args, *build_options); });

  auto* verify_cmd = cache->add_subcommand(
      "verify", "Check every record's checksum; exit 1 when any is missing or damaged");
  auto verify_args = add_config_arguments(*verify_cmd, true);
  auto verify_options = std::make_shared<CacheOptions>();
  add_sequences(verify_cmd, verify_options);
  verify_cmd->callback([verify_args, verify_options] { verify(*verify_args, *verify_options); });

  auto* preview_cmd = cache->add_subcommand(
      "preview",
      "PNG of one frame: every channel and the composite of each projection (paper Figure 1)");
  auto preview_args = add_config_arguments(*preview_cmd, true);
  auto preview_options = std::make_shared<CacheOptions>();
  preview_cmd->add_option("--sequence", preview_options->sequences,
                          "Sequence (default: the first of dataset.sequences)");
  preview_cmd
      ->add_option("--frame", preview_options->frame, "Frame id (KITTI: the scan's file number)")
      ->required();
  preview_cmd->add_option("--out", preview_options->out, "PNG file to write")->required();
  preview_cmd->callback(
      [preview_args, preview_options] { preview(*preview_args, *preview_options); });
}

}  // namespace lidarpr::app
