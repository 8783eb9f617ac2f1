#include "experiment/loop_replay.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <thread>
#include <unordered_map>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/npy.h"
#include "core/progress.h"
#include "core/rng.h"
#include "core/version.h"
#include "data/open_sequence.h"
#include "data/poses.h"
#include "eval/plot.h"
#include "eval/trajectory_error.h"
#include "experiment/loop_graph.h"
#include "experiment/stages.h"
#include "recognition/odometry_drift.h"
#include "recognition/relocalizer.h"
#include "recognizer_factory/recognizer_factory.h"

namespace lidarpr::experiment {
namespace {

namespace fs = std::filesystem;
using recognition::LoopDecision;
using recognition::PlaceRecognizer;

double milliseconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

LatencySummary summarize(std::vector<double> values) {
  LatencySummary out;
  if (values.empty()) return out;
  std::sort(values.begin(), values.end());
  const auto at = [&](double q) {
    const auto index =
        static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size()))) - 1;
    return values[std::min(values.size() - 1, std::max<std::size_t>(index, 0))];
  };
  out.p50 = at(0.50);
  out.p95 = at(0.95);
  out.p99 = at(0.99);
  out.max = values.back();
  double sum = 0;
  for (double v : values) sum += v;
  out.mean = sum / static_cast<double>(values.size());
  return out;
}

nlohmann::json latency_json(const LatencySummary& s) {
  return {{"p50_ms", s.p50},
          {"p95_ms", s.p95},
          {"p99_ms", s.p99},
          {"max_ms", s.max},
          {"mean_ms", s.mean}};
}

/// One replayed scan: the decision, the time to read it, and what the ground truth says.
struct ReplayRow {
  std::int64_t frame_id = 0;
  double timestamp_s = 0;
  double read_ms = 0;
  LoopDecision decision;
  double truth_distance_m = std::nan("");  ///< Between the query and its candidate (ground truth)
  bool revisit_exists = false;             ///< An entry within the temporal gates is a true revisit
  bool correct = false;                    ///< The candidate is a true revisit
  Eigen::Isometry3d estimate = Eigen::Isometry3d::Identity();  ///< The odometry's pose
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();     ///< The ground truth's
  double optimize_ms = 0;  ///< Pose-graph optimisations run while this scan was the latest
  /// Relocalising: the scan was handed to the recognizer in the map's frame (located).
  bool handed_in_map_frame = false;
};

/// The ground truth of every map entry (a loaded map's, then the replay's scans), in id
/// order: positions score the candidates; full poses, when known, judge relative poses.
using recognition::EntryTruth;

/// A measured relative pose is wrong when it is off the ground truth's by more than these
/// (a registration onto a look-alike, or an injected closure).
constexpr double kWrongTranslationM = 1.0, kWrongRotationDeg = 2.0;

bool wrong_relative_pose(const Eigen::Isometry3d& T_world_candidate,
                         const Eigen::Isometry3d& T_world_query,
                         const Eigen::Isometry3d& measured_T_candidate_query) {
  const Eigen::Isometry3d error =
      measured_T_candidate_query.inverse() * (T_world_candidate.inverse() * T_world_query);
  const double rotation_deg = Eigen::AngleAxisd(error.rotation()).angle() * 180.0 / M_PI;
  return error.translation().norm() > kWrongTranslationM || rotation_deg > kWrongRotationDeg;
}

/// Whether the closure of query `query` onto entry `candidate` measured wrong; by position
/// (farther apart than `positive_distance`) when the candidate's full truth is unknown.
bool wrong_closure(const EntryTruth& truth, std::int64_t candidate, std::int64_t query,
                   const Eigen::Isometry3d& measured, double positive_distance) {
  const auto c = static_cast<std::size_t>(candidate), q = static_cast<std::size_t>(query);
  if (truth.poses[c] && truth.poses[q]) {
    return wrong_relative_pose(*truth.poses[c], *truth.poses[q], measured);
  }
  return (truth.positions[c] - truth.positions[q]).norm() >= positive_distance;
}

/// Scans of a replay of `scans` at which a false closure is injected, in order: drawn from
/// the second half, where places 50 m back exist.
std::vector<std::size_t> injection_scans(std::size_t scans, int count, Rng rng) {
  std::vector<std::size_t> out;
  if (count <= 0 || scans < 4) return out;
  for (int i = 0; i < count; ++i) {
    out.push_back(scans / 2 + static_cast<std::size_t>(rng.uniform_index(scans - scans / 2)));
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// Adds a false closure to node `query_node` from a random earlier node at least 50 m away
/// (ground truth), or the farthest when none is, as pose_graph.inject_false_closures
/// describes; false when there is no earlier node.
/// Nodes are map entries: the replay's scans from `first_node` on (`node_truth` holds them).
bool inject_false_closure(LoopGraph& graph, const std::vector<Eigen::Vector3d>& node_truth,
                          std::int64_t first_node, std::int64_t query_node, Rng& rng,
                          double& optimize_ms) {
  constexpr double kFalseClosureDistance = 50.0;
  const auto at = [&](std::int64_t node) {
    return node_truth[static_cast<std::size_t>(node - first_node)];
  };
  std::vector<std::int64_t> far;
  for (std::int64_t j = first_node; j < query_node; ++j) {
    if ((at(j) - at(query_node)).norm() > kFalseClosureDistance) far.push_back(j);
  }
  std::int64_t pick = -1;
  if (!far.empty()) {
    pick = far[static_cast<std::size_t>(rng.uniform_index(far.size()))];
  } else {  // a small world: the farthest scan
    double farthest = 0;
    for (std::int64_t j = first_node; j < query_node; ++j) {
      const double d = (at(j) - at(query_node)).norm();
      if (d > farthest) farthest = d, pick = j;
    }
  }
  if (pick < 0) return false;
  optimize_ms +=
      graph.add_closure(pick, query_node, Eigen::Isometry3d::Identity(), 0.0, true).time_ms;
  return true;
}

/// Ground-truth distance of two positions (planar when eval.planar).
double truth_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, bool planar) {
  const Eigen::Vector3d d = a - b;
  return planar ? std::hypot(d.x(), d.y()) : d.norm();
}

/// Replays the sequence into the recognizer. `truth` holds the ground truth of every map
/// entry (in id order) and grows with the replay.
/// With `graph`, each scan becomes a node (its id the entry's) and each verified closure a
/// loop edge, optimised when it arrives; a loaded map's entries are its fixed nodes.
/// With `relocalizer`, the pose estimates are in the session's own frame (starting at the
/// identity) and the relocalizer hands them to the recognizer in the map's once located.
std::vector<ReplayRow> replay(const ExperimentConfig& config, const LoopReplayOptions& options,
                              const data::Sequence& sequence, PlaceRecognizer& recognizer,
                              EntryTruth& truth, double time_offset, LoopGraph* graph = nullptr,
                              recognition::Relocalizer* relocalizer = nullptr) {
  const auto& policy = recognizer.policy();
  const double tau = config.eval.positive_distance;
  recognition::OdometryDrift drift(config.loop.odometry,
                                   Rng(config.seed).derive("loop.odometry").derive(sequence.id()));
  std::vector<ReplayRow> rows;
  // Verified decisions of the worker replace the pending ones process() returned.
  std::unordered_map<std::int64_t, std::size_t> row_of_id;
  // Map entries before the replay's first scan: a loaded map.
  const auto first_id = static_cast<std::int64_t>(truth.positions.size());
  std::vector<Eigen::Vector3d> node_truth;
  Rng injection_rng = Rng(config.seed).derive("pose_graph.inject").derive(sequence.id());
  const auto injections =
      graph ? injection_scans(sequence.size(), config.pose_graph.inject_false_closures,
                              injection_rng.derive("scans"))
            : std::vector<std::size_t>{};
  std::size_t next_injection = 0;
  // Relocalising: once a verified match located the session, the graph's nodes of it move
  // into the map's frame.
  bool located = false;
  const auto on_location = [&] {
    if (relocalizer == nullptr || located || !relocalizer->located()) return;
    located = true;
    if (graph) graph->rebase(*relocalizer->T_map_session());
  };
  // A final accepted closure joins the graph, the latest row paying for the optimisation; one
  // to the prior map only once the session is located there (before, it is a hypothesis of
  // where the session's frame lies, not a constraint between poses in one frame).
  const auto close_loop = [&](const LoopDecision& d) {
    if (graph == nullptr || !d.accepted || !d.verification) return;
    if (d.candidate->id < first_id && relocalizer && !located) return;
    if (!graph->can_close_with(d.candidate->id)) return;
    rows.back().optimize_ms +=
        graph
            ->add_closure(d.candidate->id, d.id, d.verification->T_candidate_query,
                          d.verification->fitness)
            .time_ms;
    // The back end's estimate of where the session's frame lies, from now on.
    if (located) relocalizer->set_T_map_session(graph->T_graph_odometry());
  };
  const auto take_verified = [&] {
    for (auto& verified : recognizer.take_verified()) {
      if (relocalizer) relocalizer->observe(verified);
      on_location();
      close_loop(verified);
      rows.at(row_of_id.at(verified.id)).decision = std::move(verified);
    }
  };
  std::optional<Eigen::Isometry3d> T_session_world;  // relocalising: the first estimate's inverse
  ProgressBar bar("loop " + sequence.id(), sequence.size(), config.output.progress);
  const auto wall_start = std::chrono::steady_clock::now();
  const double first_stamp = sequence.empty() ? 0 : sequence.frame(0).timestamp_s;
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    const data::FrameInfo& frame = sequence.frame(i);
    if (options.realtime) {
      std::this_thread::sleep_until(
          wall_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(frame.timestamp_s - first_stamp)));
    }
    ReplayRow row;
    row.frame_id = frame.frame_id;
    row.timestamp_s = frame.timestamp_s + time_offset;
    const auto start = std::chrono::steady_clock::now();
    const data::Scan scan = sequence.load_scan(i);
    row.read_ms = milliseconds_since(start);
    Eigen::Isometry3d estimate = drift.next(frame.T_world_sensor);
    if (relocalizer) {  // the session's own frame: its odometry starts at the identity
      if (!T_session_world) T_session_world = estimate.inverse();
      estimate = *T_session_world * estimate;
    }
    const Eigen::Vector3d position = frame.T_world_sensor.translation();
    // The truth before this scan joins: is any entry within the temporal gates a revisit?
    const std::size_t n = truth.positions.size();
    const std::size_t recent_begin =
        n > static_cast<std::size_t>(policy.exclude_recent_entries)
            ? n - static_cast<std::size_t>(policy.exclude_recent_entries)
            : 0;
    for (std::size_t j = 0; j < recent_begin && !row.revisit_exists; ++j) {
      const double t = recognizer.entry(static_cast<std::int64_t>(j)).timestamp_s;
      if (t > row.timestamp_s - policy.exclude_recent_s) continue;
      if (policy.window_s > 0 && t < row.timestamp_s - policy.window_s) continue;
      row.revisit_exists = truth_distance(position, truth.positions[j], config.eval.planar) < tau;
    }
    row.decision = with_context(fmt::format("frame {} of {}", frame.frame_id, sequence.id()), [&] {
      if (relocalizer) {
        row.handed_in_map_frame = relocalizer->located();
        return relocalizer->process(scan, estimate, row.timestamp_s, frame.frame_id);
      }
      // With a pose graph the recognizer gets the back end's estimate (the odometry corrected
      // by the closures so far), as in a SLAM system; the odometry alone otherwise.
      const Eigen::Isometry3d handed = graph ? graph->predict(estimate) : estimate;
      return recognizer.process(scan, handed, row.timestamp_s, frame.frame_id);
    });
    if (row.decision.candidate) {
      row.truth_distance_m = truth_distance(
          position, truth.positions[static_cast<std::size_t>(row.decision.candidate->id)],
          config.eval.planar);
      row.correct = row.truth_distance_m < tau;
    }
    truth.push_back(frame.T_world_sensor);
    row.estimate = estimate;
    row.truth = frame.T_world_sensor;
    row_of_id[row.decision.id] = rows.size();
    rows.push_back(std::move(row));
    if (graph) graph->add_scan(estimate);
    on_location();  // a final decision of this scan (verified in process()) may have located it
    if (graph) {
      node_truth.push_back(position);
      if (!rows.back().decision.pending) close_loop(rows.back().decision);
      for (; next_injection < injections.size() && injections[next_injection] == i;
           ++next_injection) {
        inject_false_closure(*graph, node_truth, first_id,
                             static_cast<std::int64_t>(graph->size()) - 1, injection_rng,
                             rows.back().optimize_ms);
      }
    }
    take_verified();
    bar.advance();
  }
  recognizer.wait_verified();
  take_verified();
  bar.finish();
  return rows;
}

/// Loads the map of `options.map` into the recognizer; fills the ground truth of its
/// entries and returns the time offset that puts the replay after its last entry.
double load_map(const LoopReplayOptions& options, const recognition::LoopPolicy& policy,
                PlaceRecognizer& recognizer, EntryTruth& truth) {
  if (options.map.empty()) return 0;
  recognizer.load(options.map);
  const auto n = recognizer.size();
  if (auto saved = recognition::read_map_ground_truth(options.map, n)) {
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
  spdlog::info("loaded map {} ({} entries)", options.map.string(), n);
  // Sessions stamp from their own start: the replay is shifted after the map's last entry
  // (and past the temporal exclusion), so every entry of the map is a candidate.
  return n == 0 ? 0
                : recognizer.entry(static_cast<std::int64_t>(n) - 1).timestamp_s +
                      policy.exclude_recent_s + 1.0;
}

/// Writes the ground truth of every map entry beside a saved map: full poses when every
/// entry has one, positions otherwise (what load_map() reads back).
std::unique_ptr<data::Sequence> open_replayed(const ExperimentConfig& config,
                                              const std::string& name) {
  require_listed(config, name, "--sequence");
  auto sequence = data::open_sequence(config.dataset, name);
  sequence->require_poses("a loop-closure replay (pose estimates and ground truth come from them)");
  return sequence;
}

void write_rows(const fs::path& run_dir, const std::vector<ReplayRow>& rows) {
  std::string loops =
      "frame_id,timestamp_s,candidate_frame_id,descriptor_distance,pose_distance_m,gate_radius_m,"
      "accepted,reason,verified,overlap,fitness_m2,rel_x_m,rel_y_m,rel_z_m,rel_yaw_deg,"
      "truth_distance_m,true_revisit_exists,correct\n";
  // total_ms: what the sensor's thread waits (reading the scan and process()); decided_ms:
  // until the decision is final (a verification in the worker delivered); optimize_ms: the
  // pose-graph optimisations run after this scan (0 without --optimize).
  std::string latency =
      "frame_id,read_ms,preprocess_ms,project_ms,describe_ms,search_ms,verify_ms,queue_ms,"
      "total_ms,decided_ms,optimize_ms\n";
  for (const ReplayRow& r : rows) {
    const auto& d = r.decision;
    std::string candidate = ",,,";
    if (d.candidate) {
      candidate = fmt::format("{},{:.6f},{:.3f},{:.3f}", d.candidate->frame_id,
                              d.candidate->descriptor_distance, d.candidate->pose_distance_m,
                              d.candidate->gate_radius_m);
    }
    std::string verification = "0,,,,,,";
    if (d.verification) {
      const auto& T = d.verification->T_candidate_query;
      const double yaw = std::atan2(T.linear()(1, 0), T.linear()(0, 0)) * 180.0 / M_PI;
      verification =
          fmt::format("1,{:.4f},{:.5f},{:.4f},{:.4f},{:.4f},{:.3f}", d.verification->overlap,
                      d.verification->fitness, T.translation().x(), T.translation().y(),
                      T.translation().z(), yaw);
    }
    std::string reason = d.reason;
    std::replace(reason.begin(), reason.end(), ',', ';');
    loops += fmt::format("{},{:.6f},{},{},{},{},{:.3f},{},{}\n", r.frame_id, r.timestamp_s,
                         candidate, d.accepted ? 1 : 0, reason, verification, r.truth_distance_m,
                         r.revisit_exists ? 1 : 0, r.correct ? 1 : 0);
    const auto& t = d.times;
    latency += fmt::format(
        "{},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f}\n", r.frame_id,
        r.read_ms, t.preprocess_ms, t.project_ms, t.describe_ms, t.search_ms, t.verify_ms,
        t.queue_ms, r.read_ms + d.process_ms, r.read_ms + d.decided_ms, r.optimize_ms);
  }
  atomic_write_file(run_dir / "loops.csv", loops);
  atomic_write_file(run_dir / "latency.csv", latency);
}

nlohmann::json trajectory_errors_json(const std::vector<Eigen::Isometry3d>& estimate,
                                      const std::vector<Eigen::Isometry3d>& truth) {
  nlohmann::json json = {
      {"ate_from_first_pose_m", eval::absolute_trajectory_error(estimate, truth, false)}};
  if (estimate.size() >= 3) {
    json["ate_aligned_m"] = eval::absolute_trajectory_error(estimate, truth, true);
  }
  json["kitti_segments"] = 0;  // a replay shorter than KITTI's shortest segment has none
  if (eval::path_length_m(truth) > eval::kShortestKittiSegmentM) {
    const auto relative = eval::kitti_relative_error(estimate, truth);
    json["kitti_translation_percent"] = relative.translation_percent;
    json["kitti_rotation_deg_per_100m"] = relative.rotation_deg_per_100m;
    json["kitti_segments"] = relative.segments;
  }
  return json;
}

/// Writes the trajectories of an optimised replay (KITTI and TUM) and returns metrics.json's
/// pose_graph section: both trajectories' errors and what the graph kept.
nlohmann::json write_trajectories(const ExperimentConfig& config,
                                  const std::vector<ReplayRow>& rows, const LoopGraph& graph,
                                  const EntryTruth& entry_truth, bool relocalizing,
                                  const fs::path& run_dir, LoopReplaySummary& summary) {
  std::vector<Eigen::Isometry3d> truth, odometry;
  std::vector<data::StampedPose> odometry_tum, optimized_tum;
  const auto optimized = graph.scan_poses();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    truth.push_back(rows[i].truth);
    odometry.push_back(rows[i].estimate);
    odometry_tum.push_back({rows[i].timestamp_s, rows[i].estimate});
    optimized_tum.push_back({rows[i].timestamp_s, optimized[i]});
  }
  atomic_write_file(run_dir / "poses_ground_truth_kitti.txt", data::format_kitti_poses(truth));
  atomic_write_file(run_dir / "poses_odometry_kitti.txt", data::format_kitti_poses(odometry));
  atomic_write_file(run_dir / "poses_optimized_kitti.txt", data::format_kitti_poses(optimized));
  atomic_write_file(run_dir / "poses_odometry_tum.txt", data::format_tum_poses(odometry_tum));
  atomic_write_file(run_dir / "poses_optimized_tum.txt", data::format_tum_poses(optimized_tum));

  // A closure is wrong when its measured relative pose is off the ground truth's by more
  // than kWrong* (a registration onto a look-alike, or an injected one); one between scans
  // farther apart than eval.positive_distance but registered right is not.
  const auto errors = graph.closure_errors();
  std::size_t wrong = 0, injected = 0, wrong_within_scale = 0, beyond_scale = 0, far_apart = 0,
              to_prior = 0;
  const auto prior = static_cast<std::int64_t>(graph.prior_size());
  for (std::size_t k = 0; k < graph.closures().size(); ++k) {
    const auto& closure = graph.closures()[k];
    const bool is_wrong = wrong_closure(entry_truth, closure.candidate_node, closure.query_node,
                                        closure.T_candidate_query, config.eval.positive_distance);
    const bool within = errors[k] <= graph.loss_scale();
    beyond_scale += within ? 0 : 1;
    injected += closure.injected ? 1 : 0;
    to_prior += closure.candidate_node < prior ? 1 : 0;
    wrong += (is_wrong && !closure.injected) ? 1 : 0;
    wrong_within_scale += (is_wrong && within) ? 1 : 0;
    far_apart +=
        truth_distance(entry_truth.positions[static_cast<std::size_t>(closure.query_node)],
                       entry_truth.positions[static_cast<std::size_t>(closure.candidate_node)],
                       config.eval.planar) >= config.eval.positive_distance
            ? 1
            : 0;
  }
  std::vector<double> optimize_ms;
  for (const auto& r : rows) {
    if (r.optimize_ms > 0) optimize_ms.push_back(r.optimize_ms);
  }
  nlohmann::json json = {
      {"nodes", graph.size() - graph.prior_size()},
      {"loaded_map_nodes", graph.prior_size()},
      {"closures", graph.closures().size()},
      {"closures_to_loaded_map", to_prior},
      {"wrong_closures", wrong},
      {"wrong_closure_rule", fmt::format("measured relative pose off the ground truth's by > {} m "
                                         "or > {} deg",
                                         kWrongTranslationM, kWrongRotationDeg)},
      {"closures_beyond_positive_distance", far_apart},
      {"injected_false_closures", injected},
      {"closures_beyond_loss_scale", beyond_scale},
      {"wrong_closures_within_loss_scale", wrong_within_scale},
      {"loss_scale", graph.loss_scale()},
      {"optimize", latency_json(summarize(optimize_ms))},
      {"odometry", trajectory_errors_json(odometry, truth)},
      {"optimized", trajectory_errors_json(optimized, truth)}};
  if (relocalizing) {
    // The session in the prior map's frame, which is its ground truth's (the map's
    // trajectory as the earlier session's replay estimated it): no alignment.
    json["optimized"]["ate_in_map_frame_m"] =
        eval::absolute_trajectory_error_in_frame(optimized, truth);
  }
  if (json["odometry"].contains("ate_aligned_m")) {
    summary.odometry_ate_m = json["odometry"]["ate_aligned_m"].get<double>();
    summary.optimized_ate_m = json["optimized"]["ate_aligned_m"].get<double>();
  }
  return json;
}

/// metrics.json's relocalization section: the replay's scans matched to the prior map
/// (entries below `first_id`), right or wrong by the relative pose they registered, and where
/// the session was located.
nlohmann::json relocalization_json(const ExperimentConfig& config,
                                   const std::vector<ReplayRow>& rows, const EntryTruth& truth,
                                   std::int64_t first_id,
                                   const recognition::Relocalizer& relocalizer) {
  const double tau = config.eval.positive_distance;
  std::size_t with_place = 0, matched = 0, correct = 0, correct_with_place = 0, handed = 0;
  std::optional<std::size_t> located_row;
  const auto located_by = relocalizer.located_by();
  std::vector<double> driven(rows.size(), 0.0);  // ground-truth path length up to each scan
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const ReplayRow& r = rows[i];
    if (i > 0)
      driven[i] = driven[i - 1] + (r.truth.translation() - rows[i - 1].truth.translation()).norm();
    bool place = false;
    for (std::int64_t j = 0; j < first_id && !place; ++j) {
      place = truth_distance(r.truth.translation(), truth.positions[static_cast<std::size_t>(j)],
                             config.eval.planar) < tau;
    }
    with_place += place ? 1 : 0;
    handed += r.handed_in_map_frame ? 1 : 0;
    const auto& d = r.decision;
    if (located_by && d.id == *located_by) located_row = i;
    if (!d.accepted || !d.verification || d.candidate->id >= first_id) continue;
    ++matched;
    if (wrong_closure(truth, d.candidate->id, d.id, d.verification->T_candidate_query, tau))
      continue;
    ++correct;
    correct_with_place += place ? 1 : 0;
  }
  const auto share = [](std::size_t a, std::size_t b) {
    return b == 0 ? 0.0 : static_cast<double>(a) / static_cast<double>(b);
  };
  const auto& c = config.loop.relocalization;
  nlohmann::json json = {
      {"map_entries", first_id},
      {"confirmations", c.confirmations},
      {"correct_rule", fmt::format("a verified match to the prior map whose relative pose is "
                                   "within {} m and {} deg of the ground truth's",
                                   kWrongTranslationM, kWrongRotationDeg)},
      {"scans", rows.size()},
      {"scans_with_map_place", with_place},
      {"matched_to_map", matched},
      {"correctly_relocalized", correct},
      {"false_relocalizations", matched - correct},
      {"share_correct_of_scans", share(correct, rows.size())},
      {"share_correct_of_scans_with_map_place", share(correct_with_place, with_place)},
      {"scans_handed_in_map_frame", handed},
      {"located", relocalizer.located()}};
  if (located_row) {
    const ReplayRow& r = rows[*located_row];
    const auto& d = r.decision;
    json["located_at"] = {{"frame_id", r.frame_id},
                          {"scan", *located_row},
                          {"distance_driven_m", driven[*located_row]},
                          {"time_s", r.timestamp_s - rows.front().timestamp_s},
                          {"candidate_frame_id", d.candidate->frame_id},
                          {"correct", !wrong_closure(truth, d.candidate->id, d.id,
                                                     d.verification->T_candidate_query, tau)}};
  }
  return json;
}

std::vector<recognition::CalibrationSample> samples_of(const std::vector<ReplayRow>& rows) {
  std::vector<recognition::CalibrationSample> samples;
  for (const auto& r : rows) {
    recognition::CalibrationSample s;
    s.has_candidate = r.decision.candidate.has_value();
    if (s.has_candidate) s.distance = r.decision.candidate->descriptor_distance;
    s.correct = r.correct;
    s.revisit_exists = r.revisit_exists;
    samples.push_back(s);
  }
  return samples;
}

}  // namespace

LoopReplaySummary replay_loop(const ExperimentConfig& config, const LoopReplayOptions& options,
                              const fs::path& run_dir) {
  const auto sequence = open_replayed(config, options.sequence);
  const auto recognizer =
      recognizer_factory::make_recognizer(config, options.checkpoint, sequence->sensor());
  std::unique_ptr<LoopGraph> graph;
  if (options.optimize || config.pose_graph.optimize) {
    if (recognizer->policy().verification.method == recognition::VerificationMethod::kNone) {
      fail(
          "pose_graph.optimize (--optimize) needs verified closures, whose registrations give "
          "the loop edges their relative poses: set loop.policy.verification.method (fast_gicp)");
    }
    graph = std::make_unique<LoopGraph>(config.pose_graph);
  }
  const bool relocalizing = options.relocalize || config.loop.relocalization.enabled;
  if (relocalizing && options.map.empty()) {
    fail(
        "--relocalize (loop.relocalization.enabled) locates the session in a prior map: give "
        "it with --map <map saved by an earlier session's `lidarpr loop --save-map`>");
  }
  if (relocalizing &&
      recognizer->policy().verification.method == recognition::VerificationMethod::kNone) {
    fail(
        "--relocalize (loop.relocalization.enabled) needs verified matches, whose registrations "
        "locate the session in the map: set loop.policy.verification.method (fast_gicp)");
  }
  EntryTruth truth;
  const double offset = load_map(options, recognizer->policy(), *recognizer, truth);
  const std::size_t loaded = truth.positions.size();
  if (graph && loaded > 0) {  // the loaded map's entries: fixed nodes the session closes onto
    std::vector<std::optional<Eigen::Isometry3d>> prior;
    for (std::size_t i = 0; i < loaded; ++i) {
      prior.push_back(recognizer->entry(static_cast<std::int64_t>(i)).T_world_sensor);
    }
    graph->add_prior(prior);
  }
  std::unique_ptr<recognition::Relocalizer> relocalizer;
  if (relocalizing) {
    relocalizer =
        std::make_unique<recognition::Relocalizer>(*recognizer, config.loop.relocalization);
  }
  const auto start = std::chrono::steady_clock::now();
  const auto rows = replay(config, options, *sequence, *recognizer, truth, offset, graph.get(),
                           relocalizer.get());
  const double seconds = milliseconds_since(start) / 1000.0;

  LoopReplaySummary summary;
  summary.scans = rows.size();
  summary.threshold = *recognizer->policy().threshold;
  summary.scans_per_second = seconds > 0 ? static_cast<double>(rows.size()) / seconds : 0;
  std::vector<double> totals, decided, reads, preprocess, project, describe, search, verify, queue;
  std::vector<double> verdicts;           // decided, over the scans whose candidate was verified
  std::vector<double> with_optimization;  // total plus the optimisations run at that scan
  std::vector<eval::LoopEdge> edges;
  for (const ReplayRow& r : rows) {
    const auto& d = r.decision;
    const bool accepted = d.accepted;
    if (d.reason.rfind("verification queue full", 0) == 0) ++summary.rejected_queue_full;
    if (accepted && r.correct) {
      ++summary.counts.true_positives;
    } else if (accepted) {
      ++summary.counts.false_positives;
    } else if (r.revisit_exists) {
      ++summary.counts.false_negatives;
    } else {
      ++summary.counts.true_negatives;
    }
    if (accepted) {
      edges.push_back(
          {static_cast<std::size_t>(d.id), static_cast<std::size_t>(d.candidate->id), r.correct});
    }
    reads.push_back(r.read_ms);
    preprocess.push_back(d.times.preprocess_ms);
    project.push_back(d.times.project_ms);
    describe.push_back(d.times.describe_ms);
    search.push_back(d.times.search_ms);
    verify.push_back(d.times.verify_ms);
    queue.push_back(d.times.queue_ms);
    totals.push_back(r.read_ms + d.process_ms);
    with_optimization.push_back(r.read_ms + d.process_ms + r.optimize_ms);
    decided.push_back(r.read_ms + d.decided_ms);
    if (d.verification) verdicts.push_back(r.read_ms + d.decided_ms);
  }
  summary.total = summarize(totals);
  summary.decided = summarize(decided);
  summary.verdict = summarize(verdicts);
  write_rows(run_dir, rows);
  const auto& c = summary.counts;
  nlohmann::json metrics = {
      {"sequence", sequence->id()},
      {"scans", rows.size()},
      {"map_entries_loaded", loaded},
      {"describer", bank::identity_to_json(recognizer->describer())},
      {"threshold", summary.threshold},
      {"positive_distance_m", config.eval.positive_distance},
      {"counting", "loop_closure: every scan counts; accepted and a true revisit = TP"},
      {"true_positives", c.true_positives},
      {"false_positives", c.false_positives},
      {"false_negatives", c.false_negatives},
      {"true_negatives", c.true_negatives},
      {"precision", c.precision()},
      {"recall", c.recall()},
      {"f1", c.f1()},
      {"scans_per_second", summary.scans_per_second},
      {"latency",
       {{"read", latency_json(summarize(reads))},
        {"preprocess", latency_json(summarize(preprocess))},
        {"project", latency_json(summarize(project))},
        {"describe", latency_json(summarize(describe))},
        {"search", latency_json(summarize(search))},
        {"verify", latency_json(summarize(verify))},
        {"queue", latency_json(summarize(queue))},
        {"total", latency_json(summary.total)},
        {"decided", latency_json(summary.decided)},
        {"verdict", latency_json(summary.verdict)}}},
      {"verification",
       {{"asynchronous", recognizer->policy().verification.asynchronous},
        {"queue_capacity", recognizer->policy().verification.queue_capacity},
        {"rejected_queue_full", summary.rejected_queue_full}}},
      {"lidarpr_version", version_string()}};
  if (graph) {
    metrics["latency"]["total_with_optimization"] = latency_json(summarize(with_optimization));
    metrics["pose_graph"] = write_trajectories(
        config, rows, *graph, truth, relocalizer && relocalizer->located(), run_dir, summary);
  }
  if (relocalizer) {
    metrics["relocalization"] =
        relocalization_json(config, rows, truth, static_cast<std::int64_t>(loaded), *relocalizer);
  }
  atomic_write_file(run_dir / "metrics.json", metrics.dump(2) + "\n");
  const auto& positions = truth.positions;
  if (config.eval.plots && !positions.empty()) {
    const auto title = fmt::format("{}: accepted loop closures", sequence->id());
    if (graph) {
      eval::LabelledPath odometry{"odometry", {}}, optimized{"optimised", {}};
      // The loaded map's entries at their truth, then the replay's scans (the ground truth,
      // the first path, holds both). A relocalising session's odometry is in its own frame:
      // shown from its first pose put on the truth's.
      const auto head = positions.begin() + static_cast<std::ptrdiff_t>(loaded);
      odometry.positions = std::vector<Eigen::Vector3d>(positions.begin(), head);
      const Eigen::Isometry3d shown = relocalizer && !rows.empty()
                                          ? rows.front().truth * rows.front().estimate.inverse()
                                          : Eigen::Isometry3d::Identity();
      for (const auto& r : rows) odometry.positions.push_back((shown * r.estimate).translation());
      optimized.positions = std::vector<Eigen::Vector3d>(positions.begin(), head);
      for (const auto& T : graph->scan_poses()) optimized.positions.push_back(T.translation());
      eval::plot_trajectories(run_dir / "trajectory.png", title,
                              {{"ground truth", positions}, odometry, optimized}, edges);
    } else {
      eval::plot_loop_closures(run_dir / "trajectory.png", title, positions, edges);
    }
  }
  if (options.save_map) {
    // The map keeps the trajectory as optimised, its pose graph beside it: the next session
    // relocalises against (and anchors to) the corrected poses.
    if (graph) recognizer->set_poses(static_cast<std::int64_t>(loaded), graph->scan_poses());
    recognizer->save(run_dir / "map", [&](const fs::path& folder) {
      recognition::write_map_ground_truth(folder, truth);
      // Its nodes are the map's entries (a loaded map's fixed, map_entries_loaded in
      // metrics.json).
      if (graph) graph->save(folder / "pose_graph");
    });
  }
  // Candidates the worker had no room for are rejected unverified: how many depends on the
  // machine's load, so the line says it (docs/loop.md, figures that depend on load).
  const auto& verification = recognizer->policy().verification;
  const std::string queue_note =
      verification.method != recognition::VerificationMethod::kNone && verification.asynchronous
          ? fmt::format("; {} rejected unverified with the verification queue full (capacity {})",
                        summary.rejected_queue_full, verification.queue_capacity)
          : std::string();
  fmt::print(
      "{}: {} scans at {:.1f} scans/s; accepted {} closures ({} true, {} false), missed {}: "
      "precision {:.3f}, recall {:.3f} (threshold {:.4f}); latency p50 {:.1f} ms, p95 {:.1f} ms, "
      "max {:.1f} ms (verified closures decided after p50 {:.1f} ms, p95 {:.1f} ms){}\n",
      sequence->id(), rows.size(), summary.scans_per_second, c.true_positives + c.false_positives,
      c.true_positives, c.false_positives, c.false_negatives, c.precision(), c.recall(),
      summary.threshold, summary.total.p50, summary.total.p95, summary.total.max,
      summary.verdict.p50, summary.verdict.p95, queue_note);
  if (summary.odometry_ate_m) {
    fmt::print(
        "{}: ATE {:.2f} m with odometry alone, {:.2f} m optimised ({} closures in the graph)\n",
        sequence->id(), *summary.odometry_ate_m, *summary.optimized_ate_m,
        graph->closures().size());
  }
  if (relocalizer) {
    const auto& r = metrics["relocalization"];
    if (r.contains("located_at")) {
      fmt::print(
          "{}: located in the map after {:.0f} m (frame {}, {}); {} of {} scans relocalised "
          "correctly, {} falsely\n",
          sequence->id(), r["located_at"]["distance_driven_m"].get<double>(),
          r["located_at"]["frame_id"].get<std::int64_t>(),
          r["located_at"]["correct"].get<bool>() ? "correct" : "WRONG",
          r["correctly_relocalized"].get<std::size_t>(), rows.size(),
          r["false_relocalizations"].get<std::size_t>());
    } else {
      fmt::print("{}: never located in the map ({} scans)\n", sequence->id(), rows.size());
    }
  }
  return summary;
}

recognition::Calibration calibrate_loop(const ExperimentConfig& config,
                                        const LoopReplayOptions& options, const fs::path& run_dir) {
  const auto sequence = open_replayed(config, options.sequence);
  auto recognizer =
      recognizer_factory::make_recognizer(config, options.checkpoint, sequence->sensor(), false);
  // Every candidate that passes the gates is accepted, none verified: the distances decide.
  recognition::LoopPolicy policy = recognizer->policy();
  policy.threshold = recognition::kMaxAcceptanceThreshold;  // above any distance of unit vectors
  policy.verification.method = recognition::VerificationMethod::kNone;
  recognizer->set_policy(policy);
  EntryTruth truth;
  const double offset = load_map(options, policy, *recognizer, truth);
  const auto rows = replay(config, options, *sequence, *recognizer, truth, offset);
  write_rows(run_dir, rows);
  const auto calibration =
      recognition::calibrate_threshold(samples_of(rows), config.loop.calibration);
  const auto& c = calibration.counts;
  const std::string text = recognizer_factory::threshold_text(
      config, calibration, recognizer->describer(), sequence->id());
  const fs::path file = recognizer_factory::threshold_file(config);
  with_context(fmt::format("writing the calibrated threshold to {} ({})", file.string(),
                           config.loop.threshold_file.empty()
                               ? "output.root/<experiment>/loop_threshold.json: set "
                                 "loop.threshold_file to write it elsewhere"
                               : "loop.threshold_file"),
               [&] {
                 std::error_code error;
                 if (!file.parent_path().empty()) fs::create_directories(file.parent_path(), error);
                 if (error) fail("cannot create its folder: {}", error.message());
                 atomic_write_file(file, text);
               });
  atomic_write_file(run_dir / "threshold.json", text);
  if (config.loop.calibration.target == recognition::CalibrationTarget::kPrecision &&
      !calibration.target_met) {
    spdlog::warn("no threshold reaches precision {:.3f} on {}: the most precise one is written",
                 config.loop.calibration.target_precision, sequence->id());
  }
  fmt::print(
      "calibrated on {} ({} scans): threshold {:.4f}: precision {:.3f}, recall {:.3f}, "
      "F1 {:.3f} -> {}\n",
      sequence->id(), rows.size(), calibration.threshold, c.precision(), c.recall(), c.f1(),
      file.string());
  return calibration;
}

}  // namespace lidarpr::experiment
