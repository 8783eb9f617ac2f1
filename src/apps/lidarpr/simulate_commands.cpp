// `lidarpr simulate <config>`: writes a synthetic multi-session dataset in the native
// layout of a reader (config section `simulation`).

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <memory>
#include <string>

#include "apps/lidarpr/commands.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "experiment/run_folder.h"
#include "sim/preview.h"
#include "sim/simulator.h"

namespace lidarpr::app {
namespace {

struct SimulateOptions {
  std::string preview;  // folder for preview PNGs; empty = none
  std::size_t preview_frame = 0;
};

void simulate(const ConfigArguments& arguments, const SimulateOptions& options) {
  const auto loaded = load_config(arguments);
  const ExperimentConfig& config = loaded.config;
  const auto run = experiment::start_run(config);
  const sim::Simulation simulation(config.simulation, config.seed);
  const auto summary = simulation.write(config.output.progress, config.output.progress_interval);
  const std::string report = fmt::format(
      "sessions: {}\nframes: {}\npoints: {}\nseconds: {:.1f}\nformat root: {}\nsensor: {}\n",
      simulation.sessions().size(), summary.frames, summary.points, summary.seconds,
      config.simulation.root, simulation.sensor().name);
  atomic_write_file(run / "simulation.txt", report);
  spdlog::info("wrote {} frames ({} sessions) to {} in {:.1f} s", summary.frames,
               simulation.sessions().size(), config.simulation.root, summary.seconds);
  if (!options.preview.empty()) {
    const auto& first = simulation.sessions().front();
    if (options.preview_frame >= first.frames.size()) {
      fail("--preview-frame {} is beyond session '{}' ({} frames)", options.preview_frame,
           first.config.name, first.frames.size());
    }
    std::filesystem::create_directories(options.preview);
    const auto scan = simulation.scan(0, options.preview_frame);
    const std::filesystem::path folder(options.preview);
    sim::write_bev_png(folder / "sim_bev.png", scan);
    sim::write_range_png(folder / "sim_range.png", scan, simulation.sensor());
    spdlog::info("preview images in {}", folder.string());
  }
}

}  // namespace

void register_simulate_commands(CLI::App& app) {
  auto* command = app.add_subcommand("simulate",
                                     "Write a synthetic multi-session LiDAR dataset (section "
                                     "`simulation`) in a reader's native layout");
  auto arguments = add_config_arguments(*command, true);
  auto options = std::make_shared<SimulateOptions>();
  command->add_option("--preview", options->preview,
                      "Also write BEV and range PNGs of one scan to this folder");
  command->add_option("--preview-frame", options->preview_frame,
                      "Frame of the first session to preview");
  command->callback([arguments, options] { simulate(*arguments, *options); });
}

}  // namespace lidarpr::app
