#include "experiment/loop_replay.h"

#include <fmt/format.h>

#include <chrono>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "experiment/loop_graph.h"
#include "experiment/loop_replay_engine.h"
#include "experiment/loop_run_files.h"
#include "recognition/relocalizer.h"
#include "recognizer_factory/recognizer_factory.h"

namespace lidarpr::experiment {
namespace {

namespace fs = std::filesystem;
using recognition::PlaceRecognizer;
using recognition::VerificationMethod;

/// The pose graph of an optimised replay (--optimize, pose_graph.optimize); none otherwise.
std::unique_ptr<LoopGraph> graph_of(const ExperimentConfig& config,
                                    const LoopReplayOptions& options,
                                    const PlaceRecognizer& recognizer) {
  if (!options.optimize && !config.pose_graph.optimize) return nullptr;
  if (recognizer.policy().verification.method == VerificationMethod::kNone) {
    fail(
        "pose_graph.optimize (--optimize) needs verified closures, whose registrations give "
        "the loop edges their relative poses: set loop.policy.verification.method (fast_gicp)");
  }
  return std::make_unique<LoopGraph>(config.pose_graph);
}

/// Whether the session is relocalised in the prior map (--relocalize,
/// loop.relocalization.enabled), which then must be given and verification on.
bool relocalizing(const ExperimentConfig& config, const LoopReplayOptions& options,
                  const PlaceRecognizer& recognizer) {
  if (!options.relocalize && !config.loop.relocalization.enabled) return false;
  if (options.map.empty()) {
    fail(
        "--relocalize (loop.relocalization.enabled) locates the session in a prior map: give "
        "it with --map <map saved by an earlier session's `lidarpr loop --save-map`>");
  }
  if (recognizer.policy().verification.method == VerificationMethod::kNone) {
    fail(
        "--relocalize (loop.relocalization.enabled) needs verified matches, whose registrations "
        "locate the session in the map: set loop.policy.verification.method (fast_gicp)");
  }
  return true;
}

/// The loaded map's first `loaded` entries become the graph's fixed nodes the session closes
/// onto.
void add_prior(LoopGraph& graph, const PlaceRecognizer& recognizer, std::size_t loaded) {
  if (loaded == 0) return;
  std::vector<std::optional<Eigen::Isometry3d>> prior;
  for (std::size_t i = 0; i < loaded; ++i) {
    prior.push_back(recognizer.entry(static_cast<std::int64_t>(i)).T_world_sensor);
  }
  graph.add_prior(prior);
}

/// map/ of --save-map: the trajectory as optimised (the next session relocalises against,
/// and anchors to, the corrected poses), the entries' ground truth and the pose graph beside.
void save_map(PlaceRecognizer& recognizer, const LoopGraph* graph,
              const recognition::EntryTruth& truth, std::size_t loaded, const fs::path& folder) {
  if (graph) recognizer.set_poses(static_cast<std::int64_t>(loaded), graph->scan_poses());
  recognizer.save(folder, [&](const fs::path& saved) {
    recognition::write_map_ground_truth(saved, truth);
    // Its nodes are the map's entries (a loaded map's fixed, map_entries_loaded in metrics).
    if (graph) graph->save(saved / "pose_graph");
  });
}

}  // namespace

LoopReplaySummary replay_loop(const ExperimentConfig& config, const LoopReplayOptions& options,
                              const fs::path& run_dir) {
  const auto sequence = open_replayed(config, options.sequence);
  const auto recognizer =
      recognizer_factory::make_recognizer(config, options.checkpoint, sequence->sensor());
  const auto graph = graph_of(config, options, *recognizer);
  const bool relocalize = relocalizing(config, options, *recognizer);
  recognition::EntryTruth truth;
  const double offset = load_map(options.map, recognizer->policy(), *recognizer, truth);
  const std::size_t loaded = truth.positions.size();
  if (graph) add_prior(*graph, *recognizer, loaded);
  // After the map: the relocalizer's session starts at the recognizer's next entry.
  const auto relocalizer = relocalize ? std::make_unique<recognition::Relocalizer>(
                                            *recognizer, config.loop.relocalization)
                                      : nullptr;

  const ReplaySettings settings = replay_settings(config, options.realtime);
  const auto start = std::chrono::steady_clock::now();
  const auto rows =
      replay(settings, *sequence, *recognizer, truth, offset, graph.get(), relocalizer.get());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  LoopReplaySummary summary = summarize_replay(rows, *recognizer->policy().threshold, seconds);
  write_rows(run_dir, rows);
  nlohmann::json metrics =
      replay_metrics(sequence->id(), rows, summary, loaded, *recognizer, settings);
  if (graph) {
    metrics["latency"]["total_with_optimization"] = latency_with_optimization_json(rows);
    metrics["pose_graph"] = write_trajectories(
        settings, rows, *graph, truth, relocalizer && relocalizer->located(), run_dir, summary);
  }
  if (relocalizer) {
    metrics["relocalization"] =
        relocalization_json(settings, config.loop.relocalization.confirmations, rows, truth,
                            static_cast<std::int64_t>(loaded), *relocalizer);
  }
  atomic_write_file(run_dir / "metrics.json", metrics.dump(2) + "\n");
  if (config.eval.plots && !truth.positions.empty()) {
    plot_replay(run_dir / "trajectory.png", sequence->id(), rows, truth, loaded, graph.get(),
                relocalizer != nullptr);
  }
  if (options.save_map) save_map(*recognizer, graph.get(), truth, loaded, run_dir / "map");
  fmt::print("{}", summary_text(sequence->id(), summary, recognizer->policy().verification, metrics,
                                graph ? graph->closures().size() : 0));
  return summary;
}

}  // namespace lidarpr::experiment
