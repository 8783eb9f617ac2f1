#include "experiment/loop_replay_engine.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <optional>
#include <thread>
#include <unordered_map>

#include "core/elapsed.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/rng.h"
#include "data/open_sequence.h"
#include "experiment/false_closures.h"
#include "experiment/loop_graph.h"
#include "experiment/stages.h"
#include "recognition/odometry_drift.h"
#include "recognition/relocalizer.h"

namespace lidarpr::experiment {

namespace fs = std::filesystem;
using recognition::EntryTruth;
using recognition::LoopDecision;
using recognition::PlaceRecognizer;

ReplaySettings replay_settings(const ExperimentConfig& config, bool realtime) {
  ReplaySettings settings;
  settings.seed = config.seed;
  settings.odometry = config.loop.odometry;
  settings.positive_distance_m = config.eval.positive_distance;
  settings.planar = config.eval.planar;
  settings.inject_false_closures = config.pose_graph.inject_false_closures;
  settings.realtime = realtime;
  settings.progress = config.output.progress;
  return settings;
}

bool wrong_relative_pose(const Eigen::Isometry3d& T_world_candidate,
                         const Eigen::Isometry3d& T_world_query,
                         const Eigen::Isometry3d& measured_T_candidate_query) {
  const Eigen::Isometry3d error =
      measured_T_candidate_query.inverse() * (T_world_candidate.inverse() * T_world_query);
  const double rotation_deg = Eigen::AngleAxisd(error.rotation()).angle() * 180.0 / M_PI;
  return error.translation().norm() > kWrongTranslationM || rotation_deg > kWrongRotationDeg;
}

bool wrong_closure(const EntryTruth& truth, std::int64_t candidate, std::int64_t query,
                   const Eigen::Isometry3d& measured, double positive_distance_m) {
  const auto c = static_cast<std::size_t>(candidate), q = static_cast<std::size_t>(query);
  if (truth.poses[c] && truth.poses[q]) {
    return wrong_relative_pose(*truth.poses[c], *truth.poses[q], measured);
  }
  return (truth.positions[c] - truth.positions[q]).norm() >= positive_distance_m;
}

double truth_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, bool planar) {
  const Eigen::Vector3d d = a - b;
  return planar ? std::hypot(d.x(), d.y()) : d.norm();
}

std::unique_ptr<data::Sequence> open_replayed(const ExperimentConfig& config,
                                              const std::string& name) {
  require_listed(config, name, "--sequence");
  auto sequence = data::open_sequence(config.dataset, name);
  sequence->require_poses("a loop-closure replay (pose estimates and ground truth come from them)");
  return sequence;
}

double load_map(const fs::path& map, const recognition::LoopPolicy& policy,
                PlaceRecognizer& recognizer, EntryTruth& truth) {
  if (map.empty()) return 0;
  recognizer.load(map);
  const auto n = recognizer.size();
  if (auto saved = recognition::read_map_ground_truth(map, n)) {
    truth = std::move(*saved);
  } else {
    // A bank of `lidarpr export`: its poses are the dataset's ground truth.
    for (std::size_t i = 0; i < n; ++i) {
      const auto entry = recognizer.entry(static_cast<std::int64_t>(i));
      if (entry.T_world_sensor) {
        truth.push_back(*entry.T_world_sensor);
      } else {
        truth.positions.push_back(Eigen::Vector3d::Constant(std::nan("")));
        truth.poses.emplace_back();
      }
    }
  }
  spdlog::info("loaded map {} ({} entries)", map.string(), n);
  // Sessions stamp from their own start: the replay is shifted after the map's last entry
  // (and past the temporal exclusion), so every entry of the map is a candidate.
  return n == 0 ? 0
                : recognizer.entry(static_cast<std::int64_t>(n) - 1).timestamp_s +
                      policy.exclude_recent_s + 1.0;
}

namespace {

/// One replay's state: the rows so far, where each pending decision's row is, the graph's
/// view of the session and whether the relocalizer located it.
class Replay {
 public:
  Replay(const ReplaySettings& settings, const data::Sequence& sequence,
         PlaceRecognizer& recognizer, EntryTruth& truth, double time_offset, LoopGraph* graph,
         recognition::Relocalizer* relocalizer)
      : settings_(settings),
        sequence_(sequence),
        recognizer_(recognizer),
        truth_(truth),
        time_offset_(time_offset),
        graph_(graph),
        relocalizer_(relocalizer),
        first_id_(static_cast<std::int64_t>(truth.positions.size())),
        drift_(settings.odometry, Rng(settings.seed).derive("loop.odometry").derive(sequence.id())),
        injection_rng_(Rng(settings.seed).derive("pose_graph.inject").derive(sequence.id())) {
    if (graph_) {
      injections_ = injection_scans(sequence.size(), settings.inject_false_closures,
                                    injection_rng_.derive("scans"));
    }
  }

  std::vector<ReplayRow> run() {
    ProgressBar bar("loop " + sequence_.id(), sequence_.size(), settings_.progress);
    const auto wall_start = std::chrono::steady_clock::now();
    const double first_stamp = sequence_.empty() ? 0 : sequence_.frame(0).timestamp_s;
    for (std::size_t i = 0; i < sequence_.size(); ++i) {
      if (settings_.realtime) {
        std::this_thread::sleep_until(
            wall_start +
            std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                std::chrono::duration<double>(sequence_.frame(i).timestamp_s - first_stamp)));
      }
      step(i);
      take_verified();
      bar.advance();
    }
    recognizer_.wait_verified();
    take_verified();
    bar.finish();
    return std::move(rows_);
  }

 private:
  /// Reads scan `i`, hands it to the recognizer and records the row.
  void step(std::size_t i) {
    const data::FrameInfo& frame = sequence_.frame(i);
    ReplayRow row;
    row.frame_id = frame.frame_id;
    row.timestamp_s = frame.timestamp_s + time_offset_;
    const auto start = std::chrono::steady_clock::now();
    const data::Scan scan = sequence_.load_scan(i);
    row.read_ms = milliseconds_since(start);
    const Eigen::Isometry3d estimate = estimate_of(frame);
    const Eigen::Vector3d position = frame.T_world_sensor.translation();
    // The truth before this scan joins: is any entry within the temporal gates a revisit?
    row.revisit_exists = revisit_exists(position, row.timestamp_s);
    row.decision = with_context(fmt::format("frame {} of {}", frame.frame_id, sequence_.id()),
                                [&] { return decide(scan, estimate, row); });
    if (row.decision.candidate) {
      row.truth_distance_m = truth_distance(
          position, truth_.positions[static_cast<std::size_t>(row.decision.candidate->id)],
          settings_.planar);
      row.correct = row.truth_distance_m < settings_.positive_distance_m;
    }
    truth_.push_back(frame.T_world_sensor);
    row.estimate = estimate;
    row.truth = frame.T_world_sensor;
    row_of_id_[row.decision.id] = rows_.size();
    rows_.push_back(std::move(row));
    if (graph_) graph_->add_scan(estimate);
    on_location();  // a final decision of this scan (verified in process()) may have located it
    if (graph_) add_to_graph(i, position);
  }

  /// The odometry's estimate of `frame`; relocalising, in the session's own frame (its
  /// odometry starts at the identity).
  Eigen::Isometry3d estimate_of(const data::FrameInfo& frame) {
    const Eigen::Isometry3d estimate = drift_.next(frame.T_world_sensor);
    if (relocalizer_ == nullptr) return estimate;
    if (!T_session_world_) T_session_world_ = estimate.inverse();
    return *T_session_world_ * estimate;
  }

  /// Whether an entry the policy's temporal gates leave to a query at `timestamp_s` is
  /// within the positive distance of `position`.
  bool revisit_exists(const Eigen::Vector3d& position, double timestamp_s) const {
    const auto& policy = recognizer_.policy();
    const std::size_t n = truth_.positions.size();
    const auto recent = static_cast<std::size_t>(policy.exclude_recent_entries);
    const std::size_t recent_begin = n > recent ? n - recent : 0;
    for (std::size_t j = 0; j < recent_begin; ++j) {
      const double t = recognizer_.entry(static_cast<std::int64_t>(j)).timestamp_s;
      if (t > timestamp_s - policy.exclude_recent_s) continue;
      if (policy.window_s > 0 && t < timestamp_s - policy.window_s) continue;
      if (truth_distance(position, truth_.positions[j], settings_.planar) <
          settings_.positive_distance_m) {
        return true;
      }
    }
    return false;
  }

  LoopDecision decide(const data::Scan& scan, const Eigen::Isometry3d& estimate, ReplayRow& row) {
    if (relocalizer_) {
      row.handed_in_map_frame = relocalizer_->located();
      return relocalizer_->process(scan, estimate, row.timestamp_s, row.frame_id);
    }
    // With a pose graph the recognizer gets the back end's estimate (the odometry corrected
    // by the closures so far), as in a SLAM system; the odometry alone otherwise.
    const Eigen::Isometry3d handed = graph_ ? graph_->predict(estimate) : estimate;
    return recognizer_.process(scan, handed, row.timestamp_s, row.frame_id);
  }

  /// The latest scan's final decision and the false closures due at scan `i` join the graph.
  void add_to_graph(std::size_t i, const Eigen::Vector3d& position) {
    node_truth_.push_back(position);
    if (!rows_.back().decision.pending) close_loop(rows_.back().decision);
    for (; next_injection_ < injections_.size() && injections_[next_injection_] == i;
         ++next_injection_) {
      inject_false_closure(*graph_, node_truth_, first_id_,
                           static_cast<std::int64_t>(graph_->size()) - 1, injection_rng_,
                           rows_.back().optimize_ms);
    }
  }

  /// Relocalising: once a verified match located the session, the graph's nodes of it move
  /// into the map's frame.
  void on_location() {
    if (relocalizer_ == nullptr || located_ || !relocalizer_->located()) return;
    located_ = true;
    if (graph_) graph_->rebase(*relocalizer_->T_map_session());
  }

  /// A final accepted closure joins the graph, the latest row paying for the optimisation;
  /// one to the prior map only once the session is located there (before, it is a hypothesis
  /// of where the session's frame lies, not a constraint between poses in one frame).
  void close_loop(const LoopDecision& d) {
    if (graph_ == nullptr || !d.accepted || !d.verification) return;
    if (d.candidate->id < first_id_ && relocalizer_ && !located_) return;
    if (!graph_->can_close_with(d.candidate->id)) return;
    rows_.back().optimize_ms +=
        graph_
            ->add_closure(d.candidate->id, d.id, d.verification->T_candidate_query,
                          d.verification->fitness)
            .time_ms;
    // The back end's estimate of where the session's frame lies, from now on.
    if (located_) relocalizer_->set_T_map_session(graph_->T_graph_odometry());
  }

  /// Verified decisions of the worker replace the pending ones process() returned.
  void take_verified() {
    for (auto& verified : recognizer_.take_verified()) {
      if (relocalizer_) relocalizer_->observe(verified);
      on_location();
      close_loop(verified);
      rows_.at(row_of_id_.at(verified.id)).decision = std::move(verified);
    }
  }

  const ReplaySettings& settings_;
  const data::Sequence& sequence_;
  PlaceRecognizer& recognizer_;
  EntryTruth& truth_;
  const double time_offset_;
  LoopGraph* graph_;
  recognition::Relocalizer* relocalizer_;
  const std::int64_t first_id_;  ///< Map entries before the replay's first scan: a loaded map
  recognition::OdometryDrift drift_;
  Rng injection_rng_;
  std::vector<std::size_t> injections_;
  std::size_t next_injection_ = 0;
  std::vector<Eigen::Vector3d> node_truth_;  ///< The replay's scans' true positions
  std::optional<Eigen::Isometry3d>
      T_session_world_;  ///< Relocalising: the first estimate's inverse
  bool located_ = false;
  std::vector<ReplayRow> rows_;
  std::unordered_map<std::int64_t, std::size_t> row_of_id_;
};

}  // namespace

std::vector<ReplayRow> replay(const ReplaySettings& settings, const data::Sequence& sequence,
                              PlaceRecognizer& recognizer, EntryTruth& truth, double time_offset,
                              LoopGraph* graph, recognition::Relocalizer* relocalizer) {
  return Replay(settings, sequence, recognizer, truth, time_offset, graph, relocalizer).run();
}

}  // namespace lidarpr::experiment
