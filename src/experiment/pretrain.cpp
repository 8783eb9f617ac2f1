#include "experiment/pretrain.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "config/experiment.h"
#include "core/atomic_file.h"
#include "core/checksum.h"
#include "core/error.h"
#include "core/version.h"
#include "data/open_sequence.h"
#include "experiment/run_folder.h"
#include "experiment/stages.h"
#include "experiment/training_data.h"
#include "model/backbone.h"
#include "sim/simulator.h"
#include "train/scalar_table.h"
#include "train/session_pool.h"
#include "train/tuples.h"

namespace lidarpr::experiment {
namespace {

namespace fs = std::filesystem;

/// The keys of the pretrain section that shape the weights (not where they are written).
const std::vector<std::string> kPretrainKeys = {
    "seed",
    "model.head",
    "model.input_channels",
    "pretrain.worlds",
    "pretrain.simulate",
    "pretrain.projections",
    "pretrain.steps",
    "pretrain.batch_pairs",
    "pretrain.temperature",
    "pretrain.lr",
    "pretrain.weight_decay",
    "pretrain.grad_clip_norm",
    "pretrain.schedule",
};
/// The keys of a world's config that make its data and its positives.
const std::vector<std::string> kWorldKeys = {
    "seed",
    "dataset",
    "simulation",
    "preprocess",
    "projection",
    "cache.dtype",
    "train.tuples",
    "train.data.shared_frame",
    "train.data.blank_frames",
};

struct World {
  std::string name;  ///< The config file's stem
  ExperimentConfig config;
};

std::vector<World> load_worlds(const ExperimentConfig& config,
                               const std::vector<std::string>& overrides) {
  if (config.pretrain.worlds.empty()) {
    fail(
        "pretrain.worlds is empty: list the experiment configs of the worlds to pretrain on "
        "(e.g. configs/pretrain/outdoor.yaml)");
  }
  std::vector<World> worlds;
  for (std::size_t i = 0; i < config.pretrain.worlds.size(); ++i) {
    const fs::path file = config.pretrain.worlds[i];
    const auto context = fmt::format("pretrain.worlds[{}] = '{}'", i, file.string());
    if (!fs::is_regular_file(file)) {
      fail("{}: no such file (paths are relative to the current directory)", context);
    }
    auto loaded = with_context(context, [&] { return config::load_experiment(file, overrides); });
    for (const auto& other : worlds) {
      if (other.name == file.stem().string()) {
        fail("{}: another world is named '{}' too (worlds are named by their file stem)", context,
             other.name);
      }
    }
    worlds.push_back({file.stem().string(), std::move(loaded.config)});
  }
  return worlds;
}

/// The starting weights, checked to exist, and their checksum (read once: it goes into the
/// identity and into the written file's provenance).
struct StartWeights {
  std::string path;
  std::uint64_t checksum = 0;
  std::string text() const { return fmt::format("{} ({})", path, hex64(checksum)); }
};

StartWeights start_weights(const ExperimentConfig& config) {
  if (!fs::is_regular_file(config.model.backbone)) {
    fail(
        "model.backbone '{}' (the starting weights of pretraining) does not exist: export one "
        "with scripts/export_dinov3.py --random-init --preset tiny",
        config.model.backbone);
  }
  return {config.model.backbone, checksum_file(config.model.backbone)};
}

std::string identity_of(const ExperimentConfig& config, const StartWeights& start,
                        const std::vector<World>& worlds) {
  std::string text = config::render_keys(config, kPretrainKeys);
  text += fmt::format("start: {}\n", hex64(start.checksum));
  for (const auto& world : worlds) {
    text += fmt::format("world {}:\n{}", world.name, config::render_keys(world.config, kWorldKeys));
  }
  return hex64(checksum64(text));
}

/// Why pretrain.output cannot stand (empty when it records `identity`). A file there that
/// `lidarpr pretrain` did not write (a user's DINOv3 export under a mistyped key, say) is
/// never replaced without `force`.
std::string stale_reason(const fs::path& output, const std::string& identity, bool force) {
  if (!fs::exists(output)) return "no backbone at pretrain.output yet";
  std::string foreign;
  try {
    const model::Backbone existing(output, c10::Device(c10::kCPU));
    const auto& provenance = existing.info().provenance;
    const auto found = provenance.find("pretrain_identity");
    if (found == provenance.end()) {
      foreign = "it has no pretrain_identity attribute";
    } else if (found->second != identity) {
      return fmt::format("pretrain.output was made from other inputs ({}, now {})", found->second,
                         identity);
    } else {
      return {};
    }
  } catch (const Error& error) {
    foreign = fmt::format("it does not load as a backbone: {}", error.what());
  }
  if (!force) {
    fail(
        "pretrain.output '{}' exists and was not written by lidarpr pretrain ({}): refusing to "
        "replace it; choose another pretrain.output, or pass --force to overwrite it",
        output.string(), foreign);
  }
  return "replacing a file lidarpr pretrain did not write (--force)";
}

/// One world's frames of every sequence, through one projection, as one pool.
struct OpenedPool {
  std::vector<OpenedSequence> sequences;
  std::unique_ptr<train::ConcatFrameSource> images;
};

}  // namespace

PretrainOutcome pretrain_backbone(const ExperimentConfig& config,
                                  const std::vector<std::string>& overrides, bool force,
                                  const std::atomic<bool>& stop) {
  const auto start = start_weights(config);
  const auto worlds = load_worlds(config, overrides);
  PretrainOutcome outcome;
  outcome.backbone = config.pretrain.output;
  outcome.identity = identity_of(config, start, worlds);
  if (fs::exists(config.pretrain.output) &&
      fs::equivalent(config.pretrain.output, config.model.backbone)) {
    fail(
        "pretrain.output '{}' is model.backbone, the starting weights: pretraining would "
        "overwrite its own start; write it elsewhere",
        config.pretrain.output);
  }
  const auto stale = stale_reason(outcome.backbone, outcome.identity, force);
  if (stale.empty() && !force) {
    outcome.up_to_date = true;
    fmt::print("pretrained backbone {} is up to date (inputs {}): nothing to do\n",
               outcome.backbone.string(), outcome.identity);
    return outcome;
  }
  spdlog::info("pretraining {}: {}", outcome.backbone.string(), stale.empty() ? "--force" : stale);
  outcome.run_dir = start_run(config);

  // Data: every world simulated (when asked) and cached, then one pool per (projection,
  // world), projections outermost so that consecutive steps change world and view.
  std::string data_text;
  for (const auto& world : worlds) {
    if (config.pretrain.simulate) {
      const sim::Simulation simulation(world.config.simulation, world.config.seed);
      const auto written =
          simulation.write(config.output.progress, config.output.progress_interval);
      spdlog::info("world {}: simulated {} frames of {} sessions in {:.1f} s", world.name,
                   written.frames, simulation.sessions().size(), written.seconds);
    }
    build_caches(world.config, world.config.dataset.sequences);
  }
  std::vector<OpenedPool> opened;
  std::vector<train::PretrainPool> pools;
  opened.reserve(config.pretrain.projections.size() * worlds.size());
  for (const auto& projection : config.pretrain.projections) {
    const auto kind = projection::parse_projection(projection);
    for (const auto& world : worlds) {
      OpenedPool pool;
      std::vector<data::FrameSet> frames;
      std::vector<const train::FrameSource*> sources;
      for (const auto& name : world.config.dataset.sequences) {
        pool.sequences.push_back(with_context(fmt::format("pretrain world {}", world.name), [&] {
          return open_for_training(world.config, name, 0, projection);
        }));
        frames.push_back(pool.sequences.back().frames);
        sources.push_back(&pool.sequences.back().images());
      }
      pool.images = std::make_unique<train::ConcatFrameSource>(sources);
      train::PretrainPool entry;
      entry.name = world.name + "/" + projection;
      entry.frames = train::join_sequences(frames, world.config.train.data.shared_frame);
      entry.images = pool.images.get();
      entry.tuples = world.config.train.tuples;
      // A front view sees only its window: a revisit driven the other way shares no scene
      // with it, and one of two positives in a world driven both ways would be such a pair.
      if (kind == projection::ProjectionKind::kFront) {
        const auto& front = world.config.projection.front;
        entry.tuples =
            train::facing_within_window(entry.tuples, front.fov_max_deg - front.fov_min_deg);
      }
      entry.yaw = train::tensor_yaw_of(kind, entry.images->shape());
      pools.push_back(std::move(entry));
      opened.push_back(std::move(pool));
    }
  }
  // What the file records of its data, from the pools of the first projection (one per
  // world, in order), whose sequences are open already.
  for (std::size_t w = 0; w < worlds.size(); ++w) {
    std::vector<std::string> parts;
    for (const auto& opened_sequence : opened[w].sequences) {
      const auto& sequence = *opened_sequence.sequence;
      parts.push_back(fmt::format("{} ({} frames, data {})", sequence.id(), sequence.size(),
                                  data::dataset_identity(sequence)));
    }
    data_text += fmt::format("{}: seed {}, {}\n", worlds[w].name, worlds[w].config.seed,
                             fmt::join(parts, ", "));
  }

  train::PretrainerSettings settings{config.seed, config.model, config.pretrain, config.output};
  train::Pretrainer pretrainer(settings, pools);
  train::ScalarTable steps({"step", "pool", "loss", "accuracy", "lr_factor", "seconds"});
  outcome.summary = pretrainer.run(stop, [&](const train::PretrainStep& step) {
    steps.add_row({static_cast<double>(step.step), static_cast<double>(step.pool), step.loss,
                   step.accuracy, step.lr_factor, step.seconds});
  });
  atomic_write_file(outcome.run_dir / "steps.csv", steps.to_csv());
  if (outcome.summary.interrupted) {
    outcome.interrupted = true;
    return outcome;
  }

  // The last tenth of each pool's steps: how well the pairs of a step are told apart.
  std::map<std::size_t, std::pair<double, int>> late_accuracy;
  const auto& records = outcome.summary.steps;
  for (std::size_t k = records.size() - records.size() / 10 - 1; k < records.size(); ++k) {
    auto& [sum, count] = late_accuracy[records[k].pool];
    sum += records[k].accuracy;
    ++count;
  }
  std::vector<std::string> accuracy_text;
  for (const auto& [pool, value] : late_accuracy) {
    accuracy_text.push_back(
        fmt::format("{} {:.2f}", pools[pool].name, value.first / std::max(1, value.second)));
  }
  pretrainer.save_backbone(
      outcome.backbone,
      {{"pretrain_identity", outcome.identity},
       {"pretrain_config_hash", train::config_hash(config::render_experiment(config))},
       {"pretrain_seed", std::to_string(config.seed)},
       {"pretrain_start", start.text()},
       {"pretrain_data", data_text},
       {"pretrain_projections", fmt::format("{}", fmt::join(config.pretrain.projections, " "))},
       {"pretrain_steps", std::to_string(records.size())},
       {"pretrain_version", version_string()}});
  fmt::print(
      "pretrained {} weights for {} steps in {:.1f} s on {} pools; in-batch accuracy at the "
      "end: {}\nbackbone: {} (inputs {}); run folder {}\n",
      pretrainer.trainable_parameters(), records.size(), outcome.summary.seconds, pools.size(),
      fmt::join(accuracy_text, ", "), outcome.backbone.string(), outcome.identity,
      outcome.run_dir.string());
  return outcome;
}

}  // namespace lidarpr::experiment
