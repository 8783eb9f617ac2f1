// `lidarpr dataset info|check|stats <config>`: describe the configured sequences, read every
// scan and report every bad file, or measure what the scans look like through the pipeline.
#include <fmt/format.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "apps/lidarpr/commands.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/threads.h"
#include "data/open_sequence.h"
#include "data/recording_summary.h"
#include "data/sequence_summary.h"
#include "experiment/dataset_stats.h"

namespace lidarpr::app {
namespace {

struct DatasetOptions {
  std::shared_ptr<ConfigArguments> config;
  std::string sequence;  ///< --sequence: one sequence instead of dataset.sequences
};

std::vector<std::string> sequence_names(const data::DatasetConfig& dataset,
                                        const std::string& only) {
  if (!only.empty()) return {only};
  if (dataset.sequences.empty()) {
    fail(
        "dataset.sequences is empty: list the sequences to use in the config, or pass --sequence "
        "NAME");
  }
  return dataset.sequences;
}

std::string describe_sensor(const data::SensorModel& sensor) {
  return fmt::format("{}: {} beams, {:+.2f} .. {:+.2f} deg, range {} .. {} m", sensor.name,
                     sensor.rings(), sensor.fov_up_deg(), sensor.fov_down_deg(), sensor.min_range,
                     sensor.max_range);
}

std::string describe_criteria(const data::RevisitCriteria& c) {
  std::string text = fmt::format("closer than {} m ({})", c.distance_m, c.planar ? "2-D" : "3-D");
  if (c.exclude_frames > 0 || c.exclude_seconds > 0) {
    text += fmt::format(", excluding frames within {} frames or {} s", c.exclude_frames,
                        c.exclude_seconds);
  }
  return text;
}

/// A recording's topics, so a user sees what to name in dataset.topics.
void print_recording(const data::RecordingSummary& recording) {
  fmt::print("  recording     {} ({}), {} topics\n", recording.path, recording.container,
             recording.topics.size());
  std::size_t width = 5;
  for (const auto& topic : recording.topics) width = std::max(width, topic.name.size());
  for (const auto& topic : recording.topics) {
    fmt::print("    {:<{}}  {} ({}): {} message{}", topic.name, width, topic.type, topic.encoding,
               topic.messages, topic.messages == 1 ? "" : "s");
    if (topic.messages == 1) fmt::print(" at {:.3f} s", topic.first_s);
    if (topic.messages > 1) {
      fmt::print(", {:.2f} Hz, {:.3f} .. {:.3f} s ({:.1f} s)", topic.rate_hz, topic.first_s,
                 topic.last_s, topic.last_s - topic.first_s);
    }
    fmt::print("\n");
  }
}

void info(const DatasetOptions& options) {
  const auto loaded = load_config(*options.config);
  const data::DatasetConfig& dataset = loaded.config.dataset;
  for (const auto& name : sequence_names(dataset, options.sequence)) {
    const auto sequence = data::open_sequence(dataset, name);
    const auto s = data::summarise_sequence(*sequence, dataset.ground_truth);
    fmt::print("{}\n", s.id);
    if (dataset.format == data::DatasetFormat::kRosbag) {
      print_recording(data::summarise_recording(dataset, name));
    }
    fmt::print("  identity      {}\n", data::dataset_identity(*sequence));
    fmt::print("  frames        {} selected of {} scan files", s.frames, s.report.scans_on_disk);
    if (s.report.dropped_without_pose > 0) {
      fmt::print(" ({} outside the ground-truth time span)", s.report.dropped_without_pose);
    }
    if (s.report.dropped_by_selection > 0)
      fmt::print(" ({} dropped by selection)", s.report.dropped_by_selection);
    fmt::print("\n");
    if (s.frames > 0) {
      fmt::print("  frame ids     {} .. {}\n", sequence->frame(0).frame_id,
                 sequence->frame(sequence->size() - 1).frame_id);
    }
    fmt::print("  time span     {:.3f} .. {:.3f} s ({:.1f} s)\n", s.first_time_s, s.last_time_s,
               s.last_time_s - s.first_time_s);
    fmt::print("  sensor        {}\n", describe_sensor(sequence->sensor()));
    fmt::print("  points/scan   mean {:.0f}, min {}, max {} ({} sampled scans{}{})\n",
               s.mean_points, s.min_points, s.max_points, s.sampled_scans,
               s.scans_have_ring ? "; ring" : "", s.scans_have_time ? "; per-point time" : "");
    if (s.has_poses) {
      fmt::print("  trajectory    {:.1f} m\n", s.trajectory_length_m);
      fmt::print("  revisits      {} of {} frames have a revisit: another frame {}\n",
                 s.queries_with_revisit, s.frames, describe_criteria(dataset.ground_truth));
      if (s.report.dropped_nan_pose_rows > 0) {
        fmt::print("  ground truth  {} NaN rows dropped\n", s.report.dropped_nan_pose_rows);
      }
    } else {
      fmt::print("  poses         none: describable and exportable, not usable for evaluation\n");
    }
  }
}

void check(const DatasetOptions& options) {
  const auto loaded = load_config(*options.config);
  const data::DatasetConfig& dataset = loaded.config.dataset;
  const OutputConfig& output = loaded.config.output;
  std::size_t bad = 0, checked = 0, sequences_failed = 0;
  for (const auto& name : sequence_names(dataset, options.sequence)) {
    std::unique_ptr<data::Sequence> sequence;
    try {
      sequence = data::open_sequence(dataset, name);
    } catch (const Error& error) {
      // A sequence that cannot be opened is reported and the others are still checked.
      fmt::print("BAD  {}/{}: {}\n", data::format_name(dataset.format), name, error.what());
      ++sequences_failed;
      continue;
    }
    data::CheckResult result;
    {
      ProgressBar progress("check " + sequence->id(), sequence->size(), output.progress,
                           output.progress_interval);
      result = data::check_sequence(*sequence, [&] { progress.advance(); });
    }
    for (const auto& problem : result.problems) {
      fmt::print("BAD  {} frame {}: {}\n", sequence->id(), problem.frame_id, problem.message);
    }
    fmt::print("{}: {} scans checked, {} bad", sequence->id(), result.checked,
               result.problems.size());
    if (result.files_with_non_finite > 0) {
      fmt::print(", {} NaN/Inf points dropped in {} scans", result.dropped_non_finite,
                 result.files_with_non_finite);
    }
    if (sequence->report().dropped_without_pose > 0) {
      fmt::print(", {} scans outside the ground-truth span",
                 sequence->report().dropped_without_pose);
    }
    fmt::print("\n");
    bad += result.problems.size();
    checked += result.checked;
  }
  if (bad > 0 || sequences_failed > 0) {
    fail("dataset check failed: {} bad scan files of {} checked{}", bad, checked,
         sequences_failed > 0 ? fmt::format(", {} sequences could not be opened", sequences_failed)
                              : std::string());
  }
  fmt::print("dataset check passed: {} scans\n", checked);
}

struct StatsOptions {
  std::shared_ptr<ConfigArguments> config;
  std::string sequence;
  std::string compare;           ///< --compare: a second config, measured the same way
  std::string compare_sequence;  ///< --compare-sequence: one of its sequences
  std::string json;              ///< --json: every figure as JSON
  int threads = 0;
  projection::StatisticsOptions statistics;
};

void stats(const StatsOptions& options) {
  const auto loaded = load_config(*options.config);
  const auto only = [](const std::string& name) {
    return name.empty() ? std::vector<std::string>{} : std::vector<std::string>{name};
  };
  const int threads = static_cast<int>(worker_count(options.threads));
  const auto& preprocess = loaded.config.preprocess;
  const auto a = experiment::measure_dataset(loaded.config, preprocess, options.statistics,
                                             only(options.sequence), threads, options.config->file);
  fmt::print("{}\n{}", options.config->file, experiment::statistics_table(a));
  if (options.compare.empty()) {
    if (!options.json.empty()) experiment::write_statistics_json(options.json, a, nullptr);
    return;
  }
  const auto other = load_config(ConfigArguments{options.compare, {}});
  // The first config's preprocessing on both: the comparison is of the data.
  const auto b =
      experiment::measure_dataset(other.config, preprocess, options.statistics,
                                  only(options.compare_sequence), threads, options.compare);
  fmt::print("\n{}\n{}", options.compare, experiment::statistics_table(b));
  fmt::print(
      "\n{} beside {}, both with the preprocessing of {}; cells are mean / std; KS: the "
      "two-sample Kolmogorov-Smirnov statistic, 0 = the same distribution\n{}",
      options.config->file, options.compare, options.config->file,
      experiment::comparison_table(a, b));
  if (!options.json.empty()) experiment::write_statistics_json(options.json, a, &b);
}

void add_stats_command(CLI::App& group) {
  auto options = std::make_shared<StatsOptions>();
  auto* command = group.add_subcommand(
      "stats",
      "Points before and after preprocessing, height, intensity, BEV/polar occupancy, curvature "
      "and range-image depth edges per sequence; --compare sets a second dataset beside it with a "
      "KS statistic per distribution");
  options->config = add_config_arguments(*command, /*file_required=*/true);
  command->add_option("--sequence", options->sequence,
                      "one sequence name instead of dataset.sequences");
  command->add_option("--compare", options->compare,
                      "a second config whose dataset is measured with the first config's "
                      "preprocessing and compared");
  command->add_option("--compare-sequence", options->compare_sequence,
                      "one sequence of the --compare config instead of its dataset.sequences");
  command
      ->add_option("--frames", options->statistics.frames,
                   "frames per sequence, evenly spaced; 0 = every frame")
      ->capture_default_str();
  command
      ->add_option("--image-size", options->statistics.image_size,
                   "BEV and polar side [px] (per-scan extent)")
      ->check(CLI::Range(2, 4096))
      ->capture_default_str();
  command
      ->add_option("--range-columns", options->statistics.range_columns,
                   "range-image columns (rows: the sensor's beams)")
      ->check(CLI::Range(2, 65536))
      ->capture_default_str();
  command
      ->add_option("--depth-edge", options->statistics.depth_edge_ratio,
                   "neighbouring ranges differing by more than this share of the nearer make "
                   "a depth edge")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command->add_option("--threads", options->threads, "threads; 0 = all cores")
      ->check(CLI::NonNegativeNumber);
  command->add_option("--json", options->json, "also write every figure to this JSON file");
  command->callback([options] { stats(*options); });
}

void add_dataset_command(CLI::App& group, const char* name, const char* description,
                         void (*action)(const DatasetOptions&)) {
  auto options = std::make_shared<DatasetOptions>();
  auto* command = group.add_subcommand(name, description);
  options->config = add_config_arguments(*command, /*file_required=*/true);
  command->add_option("--sequence", options->sequence,
                      "one sequence name instead of dataset.sequences");
  command->callback([options, action] { action(*options); });
}

}  // namespace

void register_dataset_commands(CLI::App& app) {
  auto* group = app.add_subcommand("dataset", "Describe and validate the configured dataset");
  group->require_subcommand(1);
  add_dataset_command(*group, "info",
                      "Frames, time span, trajectory length, sensor, points per scan (sampled) and "
                      "revisit count of each sequence",
                      info);
  add_dataset_command(*group, "check",
                      "Read every scan; report all bad files, exit non-zero if there is any",
                      check);
  add_stats_command(*group);
}

}  // namespace lidarpr::app
