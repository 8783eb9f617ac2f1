// `lidarpr loop <config> --sequence S`: a sequence replayed as a sensor stream through the
// online recognizer (experiment/loop_replay.h), and `lidarpr loop calibrate` that picks its
// acceptance threshold on a validation session (experiment/loop_calibration.h).

#include <fmt/format.h>

#include <memory>
#include <string>

#include "apps/lidarpr/commands.h"
#include "core/error.h"
#include "experiment/loop_calibration.h"
#include "experiment/loop_replay.h"
#include "experiment/run_folder.h"

namespace lidarpr::app {
namespace {

struct LoopArguments {
  std::string sequence;
  std::string checkpoint;
  std::string map;
  bool save_map = false;
  bool realtime = false;
  bool optimize = false;
  bool relocalize = false;
};

experiment::LoopReplayOptions options_of(const LoopArguments& arguments) {
  if (arguments.sequence.empty()) {
    throw UsageError("--sequence is required: the sequence of dataset.sequences to replay");
  }
  experiment::LoopReplayOptions options;
  options.sequence = arguments.sequence;
  options.checkpoint = arguments.checkpoint;
  options.map = arguments.map;
  options.save_map = arguments.save_map;
  options.realtime = arguments.realtime;
  options.optimize = arguments.optimize;
  options.relocalize = arguments.relocalize;
  return options;
}

void add_model_options(CLI::App& command, LoopArguments& arguments) {
  command.add_option("--sequence", arguments.sequence,
                     "sequence of dataset.sequences to replay (required)");
  command.add_option("--checkpoint", arguments.checkpoint,
                     "model checkpoint written by `lidarpr train` (default: the untrained model)");
  command.add_option("--map", arguments.map,
                     "start from this map (saved by --save-map, or a bank of `lidarpr export` "
                     "made with the same model)");
}

}  // namespace

void register_loop_commands(CLI::App& app) {
  auto* loop = app.add_subcommand(
      "loop",
      "Replay a sequence as a sensor stream through online loop closure (section `loop`): "
      "loops.csv, latency.csv, metrics.json, trajectory.png; with --optimize the corrected "
      "trajectory");
  auto arguments = add_config_arguments(*loop, false);
  auto options = std::make_shared<LoopArguments>();
  add_model_options(*loop, *options);
  loop->add_flag("--save-map", options->save_map, "write the map to <run folder>/map at the end");
  loop->add_flag("--realtime", options->realtime, "feed the scans at their recorded rate");
  loop->add_flag("--optimize", options->optimize,
                 "build the pose graph and optimise it after every verified closure (section "
                 "pose_graph): the odometry and optimised trajectories and their ATE / KITTI "
                 "relative error");
  loop->add_flag("--relocalize", options->relocalize,
                 "the session's pose estimates are in its own frame, not the --map's (section "
                 "loop.relocalization): matched against the whole map until a verified match "
                 "locates it there; metrics.json reports where, and how many scans relocalised");
  loop->callback([loop, arguments, options] {
    if (!loop->get_subcommands().empty()) return;  // `loop calibrate` ran
    if (arguments->file.empty()) {
      throw UsageError("lidarpr loop needs a config file (lidarpr loop <config> --sequence S)");
    }
    const auto loaded = load_config(*arguments);
    experiment::replay_loop(loaded.config, options_of(*options),
                            experiment::start_run(loaded.config));
  });

  auto* calibrate = loop->add_subcommand(
      "calibrate",
      "Pick the acceptance threshold on a validation session (loop.calibration) and write it "
      "to loop.threshold_file, where `lidarpr loop` reads it");
  auto calibrate_arguments = add_config_arguments(*calibrate, true);
  auto calibrate_options = std::make_shared<LoopArguments>();
  add_model_options(*calibrate, *calibrate_options);
  calibrate->callback([calibrate_arguments, calibrate_options] {
    const auto loaded = load_config(*calibrate_arguments);
    experiment::calibrate_loop(loaded.config, options_of(*calibrate_options),
                               experiment::start_run(loaded.config));
  });
}

}  // namespace lidarpr::app
