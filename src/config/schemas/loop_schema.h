#pragma once
/// \file
/// YAML binding of the online recognizer's LoopConfig (section `loop`).

#include "config/schema.h"
#include "core/voxel_key.h"
#include "recognition/loop_config.h"

namespace lidarpr::config {

template <>
struct SchemaOf<recognition::VerificationConfig> {
  static void describe(Fields<recognition::VerificationConfig>& f) {
    using C = recognition::VerificationConfig;
    f.add_enum("method", &C::method,
               {{"none", recognition::VerificationMethod::kNone},
                {"icp", recognition::VerificationMethod::kIcp},
                {"gicp", recognition::VerificationMethod::kGicp},
                {"fast_gicp", recognition::VerificationMethod::kFastGicp}},
               "geometric verification of an accepted closure: none, fast_gicp (lidarpr's "
               "generalized ICP: plane normals kept per place, no PCL), icp (PCL, point to "
               "point) or gicp (PCL generalized ICP)");
    f.add("voxel_size_m", &C::voxel_size_m,
          "voxel size of the clouds kept for verification [m] (0 = every point)")
        .check([](double v) { return v == 0.0 || v >= kMinVoxelSizeM; },
               fmt::format("0 (every point) or >= {} (the grid holds 2^21 voxels per axis)",
                           kMinVoxelSizeM));
    f.add("max_correspondence_m", &C::max_correspondence_m,
          "correspondences farther apart are ignored while registering [m]")
        .greater_than(0.0);
    f.add("max_iterations", &C::max_iterations, "registration iterations at most").min(1);
    f.add("normal_neighbours", &C::normal_neighbours,
          "fast_gicp: nearest points each point's plane is fitted to")
        .min(3);
    f.add("coarse_voxels_m", &C::coarse_voxels_m,
          "fast_gicp: registrations of the clouds voxelled again at these sizes before the "
          "final one, coarsest first, correspondences within 3 voxels (a wider basin, e.g. "
          "[2.0, 1.0]); empty = one registration [m]")
        .check(
            [](const std::vector<double>& sizes) {
              for (std::size_t i = 0; i < sizes.size(); ++i) {
                if (!(sizes[i] >= 0.001 && sizes[i] <= 100.0)) return false;
                if (i > 0 && !(sizes[i] < sizes[i - 1])) return false;
              }
              return true;
            },
            "sizes in [0.001, 100] m, decreasing");
    f.add("inlier_distance_m", &C::inlier_distance_m,
          "after registration, a query point with a candidate point this near is an inlier [m]")
        .greater_than(0.0);
    f.add("min_overlap", &C::min_overlap, "share of the query's points that must be inliers")
        .range(0.0, 1.0);
    f.add("max_fitness", &C::max_fitness, "mean squared inlier distance at most [m^2]")
        .greater_than(0.0);
    f.add("asynchronous", &C::asynchronous,
          "verify in a worker thread: process() returns at once, the verified decision is "
          "delivered later (false: process() waits for it)");
    f.add("queue_capacity", &C::queue_capacity,
          "verifications waiting at most; a candidate arriving when the queue is full is "
          "rejected unverified")
        .min(1);
    f.add("max_candidates", &C::max_candidates,
          "candidates below the threshold verified in turn, nearest first, until one passes")
        .min(1);
    f.add("max_registrations", &C::max_registrations,
          "registrations one scan may cost at most, over its candidates and initial guesses")
        .min(1);
    f.add("max_registrations_from_yaw", &C::max_registrations_from_yaw,
          "a scan without a pose estimate whose nearest candidate carries the describer's yaw "
          "(Scan Context, a re-ranked model; relocalisation): at most this many registrations, "
          "one per candidate from its yaw (0: max_registrations)")
        .min(0);
  }
};

template <>
struct SchemaOf<recognition::LoopPolicy> {
  static void describe(Fields<recognition::LoopPolicy>& f) {
    using C = recognition::LoopPolicy;
    f.add("exclude_recent_s", &C::exclude_recent_s,
          "entries stamped within this of the query are never candidates [s]")
        .min(0.0);
    f.add("exclude_recent_entries", &C::exclude_recent_entries, "nor the last N entries (0 = off)")
        .min(0);
    f.add("window_s", &C::window_s, "search only entries of the last window_s seconds (0 = all)")
        .min(0.0);
    f.add("radius_gate", &C::radius_gate,
          "a candidate's pose estimate must lie within the uncertainty radius of the query's");
    f.add("radius_m", &C::radius_m, "uncertainty radius [m]").min(0.0);
    f.add("drift_per_m", &C::drift_per_m,
          "radius growth per metre travelled since the candidate (odometry drift)")
        .min(0.0);
    f.add("top_k", &C::top_k, "candidates a query returns").min(1);
    f.add("threshold", &C::threshold,
          "accept a candidate below this squared descriptor distance (unset: the calibrated "
          "threshold of loop.threshold_file); distances lie in [0, 4]")
        .greater_than(0.0)
        .max(recognition::kMaxAcceptanceThreshold);
    f.add("verification", &C::verification, "geometric verification of accepted closures");
  }
};

template <>
struct SchemaOf<recognition::MapIndexConfig> {
  static void describe(Fields<recognition::MapIndexConfig>& f) {
    f.add("factory", &recognition::MapIndexConfig::factory,
          "FAISS index_factory string of the map: Flat (exact), one without training (HNSW32) "
          "or an IVF the map trains as it grows (IVF1024,Flat: for maps of about 1M places)")
        .non_empty();
    f.add("background_training", &recognition::MapIndexConfig::background_training,
          "an IVF trains in a thread of its own and replaces the old index when done (add() "
          "never waits); false: inside the add() that reaches the training size, so that a "
          "replay's every search repeats");
  }
};

template <>
struct SchemaOf<recognition::OdometryDriftConfig> {
  static void describe(Fields<recognition::OdometryDriftConfig>& f) {
    using C = recognition::OdometryDriftConfig;
    f.add("translation_noise", &C::translation_noise,
          "replays: std of each frame's translation error per metre moved (per axis)")
        .min(0.0);
    f.add("yaw_noise_deg_per_m", &C::yaw_noise_deg_per_m,
          "replays: std of each frame's yaw error per metre moved [deg/m]")
        .min(0.0);
    f.add("scale_error", &C::scale_error,
          "replays: systematic scale error of each step's translation (0.01: 1 % too long)")
        .greater_than(-1.0);
    f.add("yaw_bias_deg_per_m", &C::yaw_bias_deg_per_m,
          "replays: systematic yaw added per metre moved [deg/m]");
  }
};

template <>
struct SchemaOf<recognition::CalibrationConfig> {
  static void describe(Fields<recognition::CalibrationConfig>& f) {
    using C = recognition::CalibrationConfig;
    f.add_enum("target", &C::target,
               {{"precision", recognition::CalibrationTarget::kPrecision},
                {"max_f1", recognition::CalibrationTarget::kMaxF1}},
               "`lidarpr loop calibrate`: the threshold of the best recall at target_precision, "
               "or of max-F1 (loop_closure counting)");
    f.add("target_precision", &C::target_precision, "precision the threshold must reach")
        .range(0.0, 1.0);
  }
};

template <>
struct SchemaOf<recognition::RelocalizationConfig> {
  static void describe(Fields<recognition::RelocalizationConfig>& f) {
    using C = recognition::RelocalizationConfig;
    f.add("enabled", &C::enabled,
          "`lidarpr loop --map`: the replayed session's pose estimates are in its own frame "
          "(no frame shared with the map; also --relocalize): matched against the whole map "
          "until a verified match locates it");
    f.add("confirmations", &C::confirmations,
          "verified matches to the prior map that must agree on the session's frame before it "
          "is adopted")
        .min(1);
    f.add("agreement_m", &C::agreement_m, "two matches agree within this translation [m]")
        .greater_than(0.0);
    f.add("agreement_deg", &C::agreement_deg, "... and this rotation [deg]")
        .greater_than(0.0)
        .max(180.0);
  }
};

template <>
struct SchemaOf<recognition::LoopConfig> {
  static void describe(Fields<recognition::LoopConfig>& f) {
    using C = recognition::LoopConfig;
    f.add("policy", &C::policy, "which past places may close a loop, and when one does");
    f.add("index", &C::index, "the map's search index");
    f.add("odometry", &C::odometry, "simulated odometry drift of `lidarpr loop` replays");
    f.add("calibration", &C::calibration, "how `lidarpr loop calibrate` picks the threshold");
    f.add("relocalization", &C::relocalization,
          "relocalisation of a session in a prior map (`lidarpr loop --map`)");
    f.add("threshold_file", &C::threshold_file,
          "where `lidarpr loop calibrate` writes the threshold and `lidarpr loop` reads it; "
          "empty = <output.root>/<experiment>/loop_threshold.json");
  }
};

}  // namespace lidarpr::config
