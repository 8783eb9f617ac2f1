#include "sim/simulator.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <exception>
#include <mutex>
#include <set>
#include <thread>

#include "core/error.h"
#include "core/progress.h"
#include "core/threads.h"
#include "sim/dataset_writer.h"

namespace lidarpr::sim {

namespace {

data::SensorModel checked_sensor(const SimulationConfig& config) {
  return with_context("simulation.sensor",
                      [&] { return data::sensor_model_preset(config.sensor); });
}

}  // namespace

Simulation::Simulation(const SimulationConfig& config, std::uint64_t seed)
    : config_(config), seed_(seed), lidar_(checked_sensor(config), config.noise) {
  if (config_.sessions.empty()) fail("simulation.sessions: expected at least one session");
  std::set<std::string> names;
  for (const auto& session : config_.sessions) {
    if (!names.insert(session.name).second)
      fail("simulation.sessions: session name '{}' appears twice", session.name);
  }
  const Rng root(seed);
  base_ = with_context("simulation.trajectory", [&] {
    return make_base_trajectory(config_.trajectory, root.derive("sim.trajectory"));
  });
  world_ = build_world(config_.world, base_.road, config_.road_width, config_.block_variety,
                       root.derive("sim.world"));
  spdlog::debug("simulation: road {:.0f} m, {} primitives, {} construction sites",
                base_.road.length(), world_.primitives.size(), world_.reserve.size());
  const Rng session_root = root.derive("sim.session");
  for (std::size_t i = 0; i < config_.sessions.size(); ++i) {
    const SessionConfig& session = config_.sessions[i];
    Rng rng = session_root.derive(i);
    auto frames = session_frames(base_, config_.trajectory, session, world_.terrain,
                                 config_.noise.mount_height, config_.road_width, i == 0,
                                 rng.derive("frames"));
    sessions_.push_back(
        Session{session,
                World(world_.terrain, world_.ground,
                      apply_session_changes(world_, session, rng.derive("changes"))),
                make_dynamic_agents(world_, session, rng.derive("dynamic")), std::move(frames)});
  }
}

data::Scan Simulation::scan(std::size_t session, std::size_t frame,
                            std::vector<std::int32_t>* hit_primitive) const {
  LIDARPR_CHECK(session < sessions_.size(), "session {} of {}", session, sessions_.size());
  const Session& s = sessions_[session];
  LIDARPR_CHECK(frame < s.frames.size(), "frame {} of {}", frame, s.frames.size());
  const FramePose& pose = s.frames[frame];
  Rng rng = Rng(seed_).derive("sim.sensor").derive(session).derive(frame);
  const auto dynamic =
      dynamic_primitives(s.agents, world_, pose.time, pose.T_world_sensor.translation().head<2>(),
                         3.0, lidar_.model().max_range + 5.0);
  return lidar_.scan(s.world, pose.T_world_sensor, rng, dynamic.empty() ? nullptr : &dynamic,
                     hit_primitive);
}

SimulationSummary Simulation::write(ProgressMode progress, double progress_interval) const {
  const auto start = std::chrono::steady_clock::now();
  auto writer = make_dataset_writer(config_.format, config_.root);
  SimulationSummary summary;
  const unsigned workers = worker_count(config_.threads);
  for (std::size_t index = 0; index < sessions_.size(); ++index) {
    const Session& session = sessions_[index];
    writer->begin_sequence(session.config.name, index);
    ProgressBar bar(fmt::format("simulate {}", session.config.name), session.frames.size(),
                    progress, progress_interval);
    std::atomic<std::size_t> next{0}, points{0};
    std::exception_ptr error;
    std::mutex error_mutex;
    auto work = [&] {
      try {
        for (std::size_t frame = next++; frame < session.frames.size(); frame = next++) {
          const auto scan = this->scan(index, frame);
          writer->write_scan(frame, session.frames[frame].time, scan);
          points += scan.size();
          bar.advance();
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = session.frames.size();
      }
    };
    std::vector<std::thread> threads;
    for (unsigned t = 1; t < workers; ++t) threads.emplace_back(work);
    work();
    for (auto& thread : threads) thread.join();
    bar.finish();
    if (error) std::rethrow_exception(error);
    writer->end_sequence(session.frames);
    summary.frames += session.frames.size();
    summary.points += points;
    spdlog::info("session {}: {} frames, {:.0f} points per scan", session.config.name,
                 session.frames.size(),
                 static_cast<double>(points) / static_cast<double>(session.frames.size()));
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace lidarpr::sim
