#include "experiment/loop_run_files.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>

#include "bank/describer_identity.h"
#include "core/atomic_file.h"
#include "core/version.h"
#include "data/poses.h"
#include "eval/plot.h"
#include "eval/trajectory_error.h"
#include "experiment/loop_graph.h"
#include "recognition/relocalizer.h"

namespace lidarpr::experiment {

namespace fs = std::filesystem;
using recognition::EntryTruth;

namespace {

nlohmann::json latency_json(const LatencySummary& s) {
  return {{"p50_ms", s.p50},
          {"p95_ms", s.p95},
          {"p99_ms", s.p99},
          {"max_ms", s.max},
          {"mean_ms", s.mean}};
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

}  // namespace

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

nlohmann::json write_trajectories(const ReplaySettings& settings,
                                  const std::vector<ReplayRow>& rows, const LoopGraph& graph,
                                  const EntryTruth& entry_truth, bool relocalized,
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
                                        closure.T_candidate_query, settings.positive_distance_m);
    const bool within = errors[k] <= graph.loss_scale();
    beyond_scale += within ? 0 : 1;
    injected += closure.injected ? 1 : 0;
    to_prior += closure.candidate_node < prior ? 1 : 0;
    wrong += (is_wrong && !closure.injected) ? 1 : 0;
    wrong_within_scale += (is_wrong && within) ? 1 : 0;
    far_apart +=
        truth_distance(entry_truth.positions[static_cast<std::size_t>(closure.query_node)],
                       entry_truth.positions[static_cast<std::size_t>(closure.candidate_node)],
                       settings.planar) >= settings.positive_distance_m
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
  if (relocalized) {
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

nlohmann::json relocalization_json(const ReplaySettings& settings, int confirmations,
                                   const std::vector<ReplayRow>& rows, const EntryTruth& truth,
                                   std::int64_t first_id,
                                   const recognition::Relocalizer& relocalizer) {
  const double tau = settings.positive_distance_m;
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
                             settings.planar) < tau;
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
  nlohmann::json json = {
      {"map_entries", first_id},
      {"confirmations", confirmations},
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

LoopReplaySummary summarize_replay(const std::vector<ReplayRow>& rows, double threshold,
                                   double seconds) {
  LoopReplaySummary summary;
  summary.scans = rows.size();
  summary.threshold = threshold;
  summary.scans_per_second = seconds > 0 ? static_cast<double>(rows.size()) / seconds : 0;
  std::vector<double> totals, decided, verdicts;  // verdicts: over the scans verified
  for (const ReplayRow& r : rows) {
    const auto& d = r.decision;
    if (d.reason.rfind("verification queue full", 0) == 0) ++summary.rejected_queue_full;
    if (d.accepted && r.correct) {
      ++summary.counts.true_positives;
    } else if (d.accepted) {
      ++summary.counts.false_positives;
    } else if (r.revisit_exists) {
      ++summary.counts.false_negatives;
    } else {
      ++summary.counts.true_negatives;
    }
    totals.push_back(r.read_ms + d.process_ms);
    decided.push_back(r.read_ms + d.decided_ms);
    if (d.verification) verdicts.push_back(r.read_ms + d.decided_ms);
  }
  summary.total = summarize(totals);
  summary.decided = summarize(decided);
  summary.verdict = summarize(verdicts);
  return summary;
}

nlohmann::json replay_metrics(const std::string& sequence_id, const std::vector<ReplayRow>& rows,
                              const LoopReplaySummary& summary, std::size_t loaded_entries,
                              const recognition::PlaceRecognizer& recognizer,
                              const ReplaySettings& settings) {
  // Each stage's time per scan, in the order metrics.json lists them.
  std::vector<double> reads, preprocess, project, describe, search, verify, queue;
  for (const ReplayRow& r : rows) {
    const auto& t = r.decision.times;
    reads.push_back(r.read_ms);
    preprocess.push_back(t.preprocess_ms);
    project.push_back(t.project_ms);
    describe.push_back(t.describe_ms);
    search.push_back(t.search_ms);
    verify.push_back(t.verify_ms);
    queue.push_back(t.queue_ms);
  }
  const auto& c = summary.counts;
  const auto& verification = recognizer.policy().verification;
  return {{"sequence", sequence_id},
          {"scans", rows.size()},
          {"map_entries_loaded", loaded_entries},
          {"describer", bank::identity_to_json(recognizer.describer())},
          {"threshold", summary.threshold},
          {"positive_distance_m", settings.positive_distance_m},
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
           {{"asynchronous", verification.asynchronous},
            {"queue_capacity", verification.queue_capacity},
            {"rejected_queue_full", summary.rejected_queue_full}}},
          {"lidarpr_version", version_string()}};
}

nlohmann::json latency_with_optimization_json(const std::vector<ReplayRow>& rows) {
  std::vector<double> with_optimization;  // total plus the optimisations run at that scan
  for (const ReplayRow& r : rows) {
    with_optimization.push_back(r.read_ms + r.decision.process_ms + r.optimize_ms);
  }
  return latency_json(summarize(with_optimization));
}

void plot_replay(const fs::path& png, const std::string& sequence_id,
                 const std::vector<ReplayRow>& rows, const EntryTruth& truth, std::size_t loaded,
                 const LoopGraph* graph, bool relocalizing) {
  const auto& positions = truth.positions;
  std::vector<eval::LoopEdge> edges;
  for (const ReplayRow& r : rows) {
    const auto& d = r.decision;
    if (!d.accepted) continue;
    edges.push_back(
        {static_cast<std::size_t>(d.id), static_cast<std::size_t>(d.candidate->id), r.correct});
  }
  const auto title = fmt::format("{}: accepted loop closures", sequence_id);
  if (graph == nullptr) {
    eval::plot_loop_closures(png, title, positions, edges);
    return;
  }
  eval::LabelledPath odometry{"odometry", {}}, optimized{"optimised", {}};
  // The loaded map's entries at their truth, then the replay's scans (the ground truth, the
  // first path, holds both). A relocalising session's odometry is in its own frame: shown
  // from its first pose put on the truth's.
  const auto head = positions.begin() + static_cast<std::ptrdiff_t>(loaded);
  odometry.positions = std::vector<Eigen::Vector3d>(positions.begin(), head);
  const Eigen::Isometry3d shown = relocalizing && !rows.empty()
                                      ? rows.front().truth * rows.front().estimate.inverse()
                                      : Eigen::Isometry3d::Identity();
  for (const auto& r : rows) odometry.positions.push_back((shown * r.estimate).translation());
  optimized.positions = std::vector<Eigen::Vector3d>(positions.begin(), head);
  for (const auto& T : graph->scan_poses()) optimized.positions.push_back(T.translation());
  eval::plot_trajectories(png, title, {{"ground truth", positions}, odometry, optimized}, edges);
}

std::string summary_text(const std::string& sequence_id, const LoopReplaySummary& summary,
                         const recognition::VerificationConfig& verification,
                         const nlohmann::json& metrics, std::size_t closures_in_graph) {
  const auto& c = summary.counts;
  // Candidates the worker had no room for are rejected unverified: how many depends on the
  // machine's load, so the line says it (docs/loop.md, figures that depend on load).
  const std::string queue_note =
      verification.method != recognition::VerificationMethod::kNone && verification.asynchronous
          ? fmt::format("; {} rejected unverified with the verification queue full (capacity {})",
                        summary.rejected_queue_full, verification.queue_capacity)
          : std::string();
  std::string text = fmt::format(
      "{}: {} scans at {:.1f} scans/s; accepted {} closures ({} true, {} false), missed {}: "
      "precision {:.3f}, recall {:.3f} (threshold {:.4f}); latency p50 {:.1f} ms, p95 {:.1f} ms, "
      "max {:.1f} ms (verified closures decided after p50 {:.1f} ms, p95 {:.1f} ms){}\n",
      sequence_id, summary.scans, summary.scans_per_second, c.true_positives + c.false_positives,
      c.true_positives, c.false_positives, c.false_negatives, c.precision(), c.recall(),
      summary.threshold, summary.total.p50, summary.total.p95, summary.total.max,
      summary.verdict.p50, summary.verdict.p95, queue_note);
  if (summary.odometry_ate_m) {
    text += fmt::format(
        "{}: ATE {:.2f} m with odometry alone, {:.2f} m optimised ({} closures in the graph)\n",
        sequence_id, *summary.odometry_ate_m, *summary.optimized_ate_m, closures_in_graph);
  }
  if (!metrics.contains("relocalization")) return text;
  const auto& r = metrics["relocalization"];
  if (!r.contains("located_at")) {
    return text +
           fmt::format("{}: never located in the map ({} scans)\n", sequence_id, summary.scans);
  }
  return text + fmt::format(
                    "{}: located in the map after {:.0f} m (frame {}, {}); {} of {} scans "
                    "relocalised correctly, {} falsely\n",
                    sequence_id, r["located_at"]["distance_driven_m"].get<double>(),
                    r["located_at"]["frame_id"].get<std::int64_t>(),
                    r["located_at"]["correct"].get<bool>() ? "correct" : "WRONG",
                    r["correctly_relocalized"].get<std::size_t>(), summary.scans,
                    r["false_relocalizations"].get<std::size_t>());
}

}  // namespace lidarpr::experiment
