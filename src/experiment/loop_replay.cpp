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
#include "projection/types.h"
#include "recognition/model_scan_describer.h"
#include "recognition/odometry_drift.h"
#include "recognition/scan_context_scan_describer.h"

namespace lidarpr::experiment {
namespace {

namespace fs = std::filesystem;
using recognition::LoopDecision;
using recognition::PlaceRecognizer;

constexpr const char* kThresholdFormat = "lidarpr-loop-threshold";
constexpr const char* kGroundTruthFile = "ground_truth_poses.npy";

double read_threshold(const fs::path& file, const recognition::DescriberIdentity& identity) {
  std::error_code error;
  if (!fs::is_regular_file(file, error)) {
    fail(
        "loop.policy.threshold is not set and there is no calibrated threshold at {}: set the "
        "key, or calibrate one with `lidarpr loop calibrate <config> --sequence <validation "
        "session>`",
        file.string());
  }
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(read_file(file));
  } catch (const nlohmann::json::exception& e) {
    fail("{}: not valid JSON ({})", file.string(), e.what());
  }
  if (!json.is_object() || !json.contains("format") || json["format"] != kThresholdFormat ||
      !json.contains("threshold") || !json["threshold"].is_number() ||
      !json.contains("describer")) {
    fail("{}: not a threshold written by `lidarpr loop calibrate`", file.string());
  }
  const auto differences = bank::identity_differences(
      bank::identity_from_json(json["describer"], file.string()), identity);
  if (!differences.empty()) {
    fail("{} was calibrated for another model: {}; calibrate again", file.string(),
         fmt::join(differences, "; "));
  }
  const double threshold = json["threshold"].get<double>();
  if (!(threshold > 0) || !(threshold <= recognition::kMaxAcceptanceThreshold)) {
    fail(
        "{}: threshold {} is not a squared distance of L2-normalised descriptors in (0, 4]: "
        "calibrate again",
        file.string(), threshold);
  }
  return threshold;
}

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
};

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
bool inject_false_closure(LoopGraph& graph, const std::vector<Eigen::Vector3d>& node_truth,
                          std::int64_t query_node, Rng& rng, double& optimize_ms) {
  constexpr double kFalseClosureDistance = 50.0;
  std::vector<std::int64_t> far;
  for (std::int64_t j = 0; j < query_node; ++j) {
    if ((node_truth[static_cast<std::size_t>(j)] - node_truth[static_cast<std::size_t>(query_node)])
            .norm() > kFalseClosureDistance) {
      far.push_back(j);
    }
  }
  std::int64_t pick = -1;
  if (!far.empty()) {
    pick = far[static_cast<std::size_t>(rng.uniform_index(far.size()))];
  } else {  // a small world: the farthest scan
    double farthest = 0;
    for (std::int64_t j = 0; j < query_node; ++j) {
      const double d = (node_truth[static_cast<std::size_t>(j)] -
                        node_truth[static_cast<std::size_t>(query_node)])
                           .norm();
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

/// Replays the sequence into the recognizer. `truth` holds the ground-truth position of
/// every map entry (in id order) and grows with the replay.
/// With `graph`, each scan becomes a node and each verified closure between replayed scans a
/// loop edge, optimised when it arrives.
std::vector<ReplayRow> replay(const ExperimentConfig& config, const LoopReplayOptions& options,
                              const data::Sequence& sequence, PlaceRecognizer& recognizer,
                              std::vector<Eigen::Vector3d>& truth, double time_offset,
                              LoopGraph* graph = nullptr) {
  const auto& policy = recognizer.policy();
  const double tau = config.eval.positive_distance;
  recognition::OdometryDrift drift(config.loop.odometry,
                                   Rng(config.seed).derive("loop.odometry").derive(sequence.id()));
  std::vector<ReplayRow> rows;
  // Verified decisions of the worker replace the pending ones process() returned.
  std::unordered_map<std::int64_t, std::size_t> row_of_id;
  // Map entries before the replay's first scan (a loaded map) are not nodes of the graph.
  const auto first_id = static_cast<std::int64_t>(truth.size());
  std::vector<Eigen::Vector3d> node_truth;
  Rng injection_rng = Rng(config.seed).derive("pose_graph.inject").derive(sequence.id());
  const auto injections =
      graph ? injection_scans(sequence.size(), config.pose_graph.inject_false_closures,
                              injection_rng.derive("scans"))
            : std::vector<std::size_t>{};
  std::size_t next_injection = 0;
  // A final accepted closure between replayed scans joins the graph, the latest row paying
  // for the optimisation.
  const auto close_loop = [&](const LoopDecision& d) {
    if (graph == nullptr || !d.accepted || !d.verification || d.candidate->id < first_id) return;
    rows.back().optimize_ms +=
        graph
            ->add_closure(d.candidate->id - first_id, d.id - first_id,
                          d.verification->T_candidate_query, d.verification->fitness)
            .time_ms;
  };
  const auto take_verified = [&] {
    for (auto& verified : recognizer.take_verified()) {
      close_loop(verified);
      rows.at(row_of_id.at(verified.id)).decision = std::move(verified);
    }
  };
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
    const Eigen::Isometry3d estimate = drift.next(frame.T_world_sensor);
    const Eigen::Vector3d position = frame.T_world_sensor.translation();
    // The truth before this scan joins: is any entry within the temporal gates a revisit?
    const std::size_t n = truth.size();
    const std::size_t recent_begin =
        n > static_cast<std::size_t>(policy.exclude_recent_entries)
            ? n - static_cast<std::size_t>(policy.exclude_recent_entries)
            : 0;
    for (std::size_t j = 0; j < recent_begin && !row.revisit_exists; ++j) {
      const double t = recognizer.entry(static_cast<std::int64_t>(j)).timestamp_s;
      if (t > row.timestamp_s - policy.exclude_recent_s) continue;
      if (policy.window_s > 0 && t < row.timestamp_s - policy.window_s) continue;
      row.revisit_exists = truth_distance(position, truth[j], config.eval.planar) < tau;
    }
    // With a pose graph the recognizer gets the back end's estimate (the odometry corrected
    // by the closures so far), as in a SLAM system; the odometry alone otherwise.
    const Eigen::Isometry3d handed = graph ? graph->predict(estimate) : estimate;
    row.decision = with_context(fmt::format("frame {} of {}", frame.frame_id, sequence.id()), [&] {
      return recognizer.process(scan, handed, row.timestamp_s, frame.frame_id);
    });
    if (row.decision.candidate) {
      row.truth_distance_m =
          truth_distance(position, truth[static_cast<std::size_t>(row.decision.candidate->id)],
                         config.eval.planar);
      row.correct = row.truth_distance_m < tau;
    }
    truth.push_back(position);
    row.estimate = estimate;
    row.truth = frame.T_world_sensor;
    row_of_id[row.decision.id] = rows.size();
    rows.push_back(std::move(row));
    if (graph) {
      graph->add_scan(estimate);
      node_truth.push_back(position);
      if (!rows.back().decision.pending) close_loop(rows.back().decision);
      for (; next_injection < injections.size() && injections[next_injection] == i;
           ++next_injection) {
        inject_false_closure(*graph, node_truth, static_cast<std::int64_t>(graph->size()) - 1,
                             injection_rng, rows.back().optimize_ms);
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

/// Loads the map of `options.map` into the recognizer; returns the ground truth of its
/// entries and the time offset that puts the replay after its last entry.
double load_map(const LoopReplayOptions& options, const recognition::LoopPolicy& policy,
                PlaceRecognizer& recognizer, std::vector<Eigen::Vector3d>& truth) {
  if (options.map.empty()) return 0;
  recognizer.load(options.map);
  const auto n = recognizer.size();
  if (fs::exists(options.map / kGroundTruthFile)) {
    const NpyArray poses = read_npy(options.map / kGroundTruthFile);
    if (poses.shape != std::vector<std::int64_t>{static_cast<std::int64_t>(n), 3}) {
      fail("{}: expected [{}, 3] positions", (options.map / kGroundTruthFile).string(), n);
    }
    const double* p = poses.data<double>();
    for (std::size_t i = 0; i < n; ++i) {
      truth.emplace_back(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
      if (!truth.back().allFinite()) {
        fail(
            "{}: entry {} holds the position [{}, {}, {}]: the ground truth that scores the "
            "replay's closures must be finite",
            (options.map / kGroundTruthFile).string(), i, p[3 * i], p[3 * i + 1], p[3 * i + 2]);
      }
    }
  } else {
    // A bank of `lidarpr export`: its poses are the dataset's ground truth.
    for (std::size_t i = 0; i < n; ++i) {
      const auto entry = recognizer.entry(static_cast<std::int64_t>(i));
      truth.push_back(entry.T_world_sensor ? Eigen::Vector3d(entry.T_world_sensor->translation())
                                           : Eigen::Vector3d::Constant(std::nan("")));
    }
  }
  spdlog::info("loaded map {} ({} entries)", options.map.string(), n);
  // Sessions stamp from their own start: the replay is shifted after the map's last entry
  // (and past the temporal exclusion), so every entry of the map is a candidate.
  return n == 0 ? 0
                : recognizer.entry(static_cast<std::int64_t>(n) - 1).timestamp_s +
                      policy.exclude_recent_s + 1.0;
}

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
  const auto relative = eval::kitti_relative_error(estimate, truth);
  if (relative.segments > 0) {
    json["kitti_translation_percent"] = relative.translation_percent;
    json["kitti_rotation_deg_per_100m"] = relative.rotation_deg_per_100m;
  }
  json["kitti_segments"] = relative.segments;
  return json;
}

/// Writes the trajectories of an optimised replay (KITTI and TUM) and returns metrics.json's
/// pose_graph section: both trajectories' errors and what the graph kept.
nlohmann::json write_trajectories(const ExperimentConfig& config,
                                  const std::vector<ReplayRow>& rows, const LoopGraph& graph,
                                  const fs::path& run_dir, LoopReplaySummary& summary) {
  std::vector<Eigen::Isometry3d> truth, odometry;
  std::vector<data::StampedPose> odometry_tum, optimized_tum;
  const auto optimized = graph.poses();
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
  // than kWrongClosure (a registration onto a look-alike, or an injected one); one between
  // scans farther apart than eval.positive_distance but registered right is not.
  constexpr double kWrongTranslationM = 1.0, kWrongRotationDeg = 2.0;
  const auto errors = graph.closure_errors();
  std::size_t wrong = 0, injected = 0, wrong_within_scale = 0, beyond_scale = 0, far_apart = 0;
  for (std::size_t k = 0; k < graph.closures().size(); ++k) {
    const auto& closure = graph.closures()[k];
    const auto& T_candidate = truth[static_cast<std::size_t>(closure.candidate_node)];
    const auto& T_query = truth[static_cast<std::size_t>(closure.query_node)];
    const Eigen::Isometry3d error =
        closure.T_candidate_query.inverse() * (T_candidate.inverse() * T_query);
    const double rotation_deg = Eigen::AngleAxisd(error.rotation()).angle() * 180.0 / M_PI;
    const bool is_wrong =
        error.translation().norm() > kWrongTranslationM || rotation_deg > kWrongRotationDeg;
    const bool within = errors[k] <= graph.loss_scale();
    beyond_scale += within ? 0 : 1;
    injected += closure.injected ? 1 : 0;
    wrong += (is_wrong && !closure.injected) ? 1 : 0;
    wrong_within_scale += (is_wrong && within) ? 1 : 0;
    far_apart += truth_distance(T_query.translation(), T_candidate.translation(),
                                config.eval.planar) >= config.eval.positive_distance
                     ? 1
                     : 0;
  }
  std::vector<double> optimize_ms;
  for (const auto& r : rows) {
    if (r.optimize_ms > 0) optimize_ms.push_back(r.optimize_ms);
  }
  nlohmann::json json = {
      {"nodes", graph.size()},
      {"closures", graph.closures().size()},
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
  if (json["odometry"].contains("ate_aligned_m")) {
    summary.odometry_ate_m = json["odometry"]["ate_aligned_m"].get<double>();
    summary.optimized_ate_m = json["optimized"]["ate_aligned_m"].get<double>();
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

fs::path threshold_file(const ExperimentConfig& config) {
  if (!config.loop.threshold_file.empty()) return config.loop.threshold_file;
  return fs::path(config.output.root) / config.experiment / "loop_threshold.json";
}

namespace {

/// The place model of model.* over train.data.projection.
std::unique_ptr<recognition::ScanDescriber> model_describer(const ExperimentConfig& config,
                                                            const fs::path& checkpoint,
                                                            const data::SensorModel& sensor) {
  recognition::ModelDescriberOptions options;
  options.preprocess = config.preprocess;
  options.projection = config.projection;
  options.kind = projection::parse_projection(config.train.data.projection);
  options.tensor_dtype = config.cache.dtype;
  options.model = config.model;
  options.checkpoint = checkpoint;
  options.seed = config.seed;
  options.sensor = sensor;
  auto describer = std::make_unique<recognition::ModelScanDescriber>(options);
  if (describer->head_needs_initialization()) {
    fail(
        "an untrained NetVLAD head has no clusters: give a trained checkpoint (--checkpoint), or "
        "use a head without initialisation (model.head.type mean_std)");
  }
  return describer;
}

}  // namespace

std::unique_ptr<PlaceRecognizer> make_recognizer(const ExperimentConfig& config,
                                                 const fs::path& checkpoint,
                                                 const data::SensorModel& sensor,
                                                 bool need_threshold) {
  std::unique_ptr<recognition::ScanDescriber> describer;
  if (config.describer == DescriberKind::kScanContext) {
    if (!checkpoint.empty()) {
      fail("--checkpoint {}: describer: scan_context is training-free (no model to load it into)",
           checkpoint.string());
    }
    describer = std::make_unique<recognition::ScanContextScanDescriber>(config.scan_context);
  } else {
    describer = model_describer(config, checkpoint, sensor);
  }
  recognition::LoopPolicy policy = config.loop.policy;
  if (!policy.threshold && need_threshold) {
    policy.threshold = read_threshold(threshold_file(config), describer->identity());
  }
  return std::make_unique<PlaceRecognizer>(std::move(describer), policy, config.loop.index);
}

LoopReplaySummary replay_loop(const ExperimentConfig& config, const LoopReplayOptions& options,
                              const fs::path& run_dir) {
  const auto sequence = open_replayed(config, options.sequence);
  const auto recognizer = make_recognizer(config, options.checkpoint, sequence->sensor());
  std::unique_ptr<LoopGraph> graph;
  if (options.optimize || config.pose_graph.optimize) {
    if (recognizer->policy().verification.method == recognition::VerificationMethod::kNone) {
      fail(
          "pose_graph.optimize (--optimize) needs verified closures, whose registrations give "
          "the loop edges their relative poses: set loop.policy.verification.method (fast_gicp)");
    }
    graph = std::make_unique<LoopGraph>(config.pose_graph);
  }
  std::vector<Eigen::Vector3d> truth;
  const double offset = load_map(options, recognizer->policy(), *recognizer, truth);
  const std::size_t loaded = truth.size();
  const auto start = std::chrono::steady_clock::now();
  const auto rows = replay(config, options, *sequence, *recognizer, truth, offset, graph.get());
  const double seconds = milliseconds_since(start) / 1000.0;

  LoopReplaySummary summary;
  summary.scans = rows.size();
  summary.threshold = *recognizer->policy().threshold;
  summary.scans_per_second = seconds > 0 ? static_cast<double>(rows.size()) / seconds : 0;
  std::vector<double> totals, decided, reads, preprocess, project, describe, search, verify, queue;
  std::vector<double> verdicts;           // decided, over the scans whose candidate was verified
  std::vector<double> with_optimization;  // total plus the optimisations run at that scan
  std::vector<eval::LoopEdge> edges;
  std::size_t queue_full = 0;
  for (const ReplayRow& r : rows) {
    const auto& d = r.decision;
    const bool accepted = d.accepted;
    if (d.reason.rfind("verification queue full", 0) == 0) ++queue_full;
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
        {"rejected_queue_full", queue_full}}},
      {"lidarpr_version", version_string()}};
  if (graph) {
    metrics["latency"]["total_with_optimization"] = latency_json(summarize(with_optimization));
    metrics["pose_graph"] = write_trajectories(config, rows, *graph, run_dir, summary);
  }
  atomic_write_file(run_dir / "metrics.json", metrics.dump(2) + "\n");
  if (config.eval.plots && !truth.empty()) {
    const auto title = fmt::format("{}: accepted loop closures", sequence->id());
    if (graph) {
      eval::LabelledPath odometry{"odometry", {}}, optimized{"optimised", {}};
      // The replay's scans only; the ground truth (the first path) holds a loaded map too.
      odometry.positions = std::vector<Eigen::Vector3d>(truth.begin(), truth.begin() + loaded);
      for (const auto& r : rows) odometry.positions.push_back(r.estimate.translation());
      optimized.positions = std::vector<Eigen::Vector3d>(truth.begin(), truth.begin() + loaded);
      for (const auto& T : graph->poses()) optimized.positions.push_back(T.translation());
      eval::plot_trajectories(run_dir / "trajectory.png", title,
                              {{"ground truth", truth}, odometry, optimized}, edges);
    } else {
      eval::plot_loop_closures(run_dir / "trajectory.png", title, truth, edges);
    }
  }
  if (options.save_map) {
    recognizer->save(run_dir / "map", [&](const fs::path& folder) {
      std::vector<double> positions;
      for (const auto& p : truth) positions.insert(positions.end(), {p.x(), p.y(), p.z()});
      write_npy(folder / kGroundTruthFile, positions, {static_cast<std::int64_t>(truth.size()), 3});
      // The replay's trajectory as optimised: its nodes are the entries after the loaded
      // map's (map_entries_loaded in metrics.json).
      if (graph) graph->save(folder / "pose_graph");
    });
  }
  fmt::print(
      "{}: {} scans at {:.1f} scans/s; accepted {} closures ({} true, {} false), missed {}: "
      "precision {:.3f}, recall {:.3f} (threshold {:.4f}); latency p50 {:.1f} ms, p95 {:.1f} ms, "
      "max {:.1f} ms (verified closures decided after p50 {:.1f} ms, p95 {:.1f} ms)\n",
      sequence->id(), rows.size(), summary.scans_per_second, c.true_positives + c.false_positives,
      c.true_positives, c.false_positives, c.false_negatives, c.precision(), c.recall(),
      summary.threshold, summary.total.p50, summary.total.p95, summary.total.max,
      summary.verdict.p50, summary.verdict.p95);
  if (summary.odometry_ate_m) {
    fmt::print(
        "{}: ATE {:.2f} m with odometry alone, {:.2f} m optimised ({} closures in the graph)\n",
        sequence->id(), *summary.odometry_ate_m, *summary.optimized_ate_m,
        graph->closures().size());
  }
  return summary;
}

recognition::Calibration calibrate_loop(const ExperimentConfig& config,
                                        const LoopReplayOptions& options, const fs::path& run_dir) {
  const auto sequence = open_replayed(config, options.sequence);
  auto recognizer = make_recognizer(config, options.checkpoint, sequence->sensor(), false);
  // Every candidate that passes the gates is accepted, none verified: the distances decide.
  recognition::LoopPolicy policy = recognizer->policy();
  policy.threshold = recognition::kMaxAcceptanceThreshold;  // above any distance of unit vectors
  policy.verification.method = recognition::VerificationMethod::kNone;
  recognizer->set_policy(policy);
  std::vector<Eigen::Vector3d> truth;
  const double offset = load_map(options, policy, *recognizer, truth);
  const auto rows = replay(config, options, *sequence, *recognizer, truth, offset);
  write_rows(run_dir, rows);
  const auto calibration =
      recognition::calibrate_threshold(samples_of(rows), config.loop.calibration);
  const auto& c = calibration.counts;
  const bool by_precision =
      config.loop.calibration.target == recognition::CalibrationTarget::kPrecision;
  const nlohmann::json json = {{"format", kThresholdFormat},
                               {"version", 1},
                               {"threshold", calibration.threshold},
                               {"describer", bank::identity_to_json(recognizer->describer())},
                               {"sequence", sequence->id()},
                               {"target", by_precision ? "precision" : "max_f1"},
                               {"target_precision", config.loop.calibration.target_precision},
                               {"target_met", calibration.target_met},
                               {"precision", c.precision()},
                               {"recall", c.recall()},
                               {"f1", c.f1()},
                               {"true_positives", c.true_positives},
                               {"false_positives", c.false_positives},
                               {"false_negatives", c.false_negatives},
                               {"true_negatives", c.true_negatives},
                               {"positive_distance_m", config.eval.positive_distance}};
  const fs::path file = threshold_file(config);
  with_context(fmt::format("writing the calibrated threshold to {} ({})", file.string(),
                           config.loop.threshold_file.empty()
                               ? "output.root/<experiment>/loop_threshold.json: set "
                                 "loop.threshold_file to write it elsewhere"
                               : "loop.threshold_file"),
               [&] {
                 std::error_code error;
                 if (!file.parent_path().empty()) fs::create_directories(file.parent_path(), error);
                 if (error) fail("cannot create its folder: {}", error.message());
                 atomic_write_file(file, json.dump(2) + "\n");
               });
  atomic_write_file(run_dir / "threshold.json", json.dump(2) + "\n");
  if (by_precision && !calibration.target_met) {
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
