// The online recognizer used as a SLAM system uses it (no CLI): a simulated two-lap
// session, the tiny random-init backbone, BEV 64 x 64.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <future>
#include <limits>
#include <memory>
#include <mutex>
#include <thread>

#include "model/model_fixture.h"
#include "model/place_model.h"
#include "projection/cache_key.h"
#include "recognition/centroid_describer.h"
#include "recognition/model_scan_describer.h"
#include "recognition/place_recognizer.h"
#include "sim/simulator.h"
#include "support/error_matchers.h"
#include "support/pose_errors.h"
#include "support/random_vectors.h"
#include "support/test_support.h"
#include "support/tiny_world.h"
#include "support/turned_scan.h"

namespace lidarpr::recognition {
namespace {

using lidarpr::testing::CentroidDescriber;
using lidarpr::testing::pose_error;
using lidarpr::testing::TempDir;
using lidarpr::testing::ThrowsError;
using ::testing::HasSubstr;

/// The tiny two-session world, cast in memory (session 1 drives 3.5 m to the left).
const sim::Simulation& simulation() {
  static const sim::Simulation simulation(lidarpr::testing::tiny_two_session_world(), 5);
  return simulation;
}

ModelDescriberOptions describer_options(const std::filesystem::path& backbone) {
  ModelDescriberOptions options;
  options.kind = projection::ProjectionKind::kBev;
  options.projection.bev.height = options.projection.bev.width = 64;
  options.projection.bev.extent = projection::Extent::kFixed;
  options.projection.bev.half_extent = 40.0;
  options.model = model::testing::tiny_config(backbone);
  options.model.input_channels = 3;
  options.model.head.type = model::HeadType::kMeanStd;
  options.seed = 7;
  options.sensor = simulation().sensor();
  return options;
}

LoopPolicy gated_policy() {
  LoopPolicy policy;
  policy.exclude_recent_s = 3.0;  // 6 frames
  policy.radius_m = 8.0;
  policy.top_k = 3;
  policy.threshold = 4.0;  // every candidate that passes the gates is accepted
  return policy;
}

struct Processed {
  std::vector<LoopDecision> decisions;
};

Processed process_session(PlaceRecognizer& recognizer, std::size_t session) {
  Processed out;
  const auto& frames = simulation().sessions()[session].frames;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    out.decisions.push_back(recognizer.process(simulation().scan(session, i),
                                               frames[i].T_world_sensor, frames[i].time,
                                               static_cast<std::int64_t>(100 + i)));
  }
  return out;
}

TEST(PlaceRecognizer, ProcessGatesCandidatesAndIsDeterministic) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  const auto& frames = simulation().sessions()[0].frames;
  ASSERT_EQ(frames.size(), 30u);
  std::vector<Processed> runs;
  for (int run = 0; run < 2; ++run) {
    PlaceRecognizer recognizer(std::make_unique<ModelScanDescriber>(describer_options(backbone)),
                               gated_policy());
    runs.push_back(process_session(recognizer, 0));
    EXPECT_EQ(recognizer.size(), 30u);
    EXPECT_EQ(recognizer.entry(29).frame_id, 129);
  }
  std::size_t accepted = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const LoopDecision& d = runs[0].decisions[i];
    EXPECT_EQ(d.id, static_cast<std::int64_t>(i));
    if (frames[i].time < 3.0) {
      // Nothing is older than the exclusion yet.
      EXPECT_FALSE(d.candidate) << i;
      EXPECT_EQ(d.reason, "no candidate passed the gates") << i;
      continue;
    }
    if (!d.candidate) continue;
    EXPECT_LE(d.candidate->pose_distance_m, d.candidate->gate_radius_m) << i;
    EXPECT_LE(frames[static_cast<std::size_t>(d.candidate->id)].time, frames[i].time - 3.0) << i;
    EXPECT_EQ(d.candidate->frame_id, 100 + d.candidate->id);
    accepted += d.accepted;
    // The same decisions, to the bit, in the second run.
    const LoopDecision& e = runs[1].decisions[i];
    ASSERT_TRUE(e.candidate) << i;
    EXPECT_EQ(e.candidate->id, d.candidate->id) << i;
    EXPECT_EQ(e.candidate->descriptor_distance, d.candidate->descriptor_distance) << i;
    EXPECT_EQ(e.accepted, d.accepted) << i;
  }
  // On the second lap every frame has its first-lap twin within the radius.
  for (std::size_t i = 15; i < 30; ++i) EXPECT_TRUE(runs[0].decisions[i].accepted) << i;
  EXPECT_GE(accepted, 15u);
  EXPECT_GT(runs[0].decisions[20].times.describe_ms, 0.0);
}

/// The tiny model over 32 x 64 fixed-extent polar images, re-ranked by column shift (and the
/// BEV model of describer_options by rotation search).
ModelDescriberOptions column_shift_options(const std::filesystem::path& backbone) {
  ModelDescriberOptions options = describer_options(backbone);
  options.kind = projection::ProjectionKind::kPolar;
  options.projection.polar.height = 32;
  options.projection.polar.width = 64;
  options.projection.polar.extent = projection::Extent::kFixed;
  options.projection.polar.max_radius = 40.0;
  options.rerank.enabled = true;
  return options;
}

TEST(ModelScanDescriber, ColumnShiftReRanksTheCandidatesAndGivesTheirYaw) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  const auto& frames = simulation().sessions()[0].frames;
  ModelScanDescriber probe(column_shift_options(backbone));
  const auto reranking = probe.reranking();
  EXPECT_EQ(reranking.kind_name(), "column_shift");
  EXPECT_EQ(reranking.width, 60u * 3 * 4);
  // Frame 19 (frame 4's second-lap twin) seen by a sensor turned 120 degrees: its row
  // aligns with frame 4's at that yaw.
  const data::Scan turned = lidarpr::testing::turned_scan(simulation().scan(0, 19), 120.0);
  std::vector<float> twin_row, turned_row;
  probe.describe_with_row(simulation().scan(0, 4), nullptr, twin_row);
  probe.describe_with_row(turned, nullptr, turned_row);
  ASSERT_EQ(twin_row.size(), reranking.width);
  const auto comparison = probe.compare(turned_row.data(), twin_row.data());
  ASSERT_TRUE(comparison.yaw_deg);
  EXPECT_LE(std::abs(std::remainder(*comparison.yaw_deg - 120.0, 360.0)), 9.0)
      << *comparison.yaw_deg;  // half a sector, and frame 19 is not exactly at frame 4
  // In the recognizer: the first lap as the map; the turned scan without a pose estimate
  // finds its twin by the aligned distance, and verification starts from that yaw.
  LoopPolicy policy;
  policy.exclude_recent_s = 0;
  policy.threshold = 2.0;
  policy.top_k = 3;
  policy.verification.method = VerificationMethod::kFastGicp;
  policy.verification.voxel_size_m = 0.3;
  policy.verification.asynchronous = false;
  PlaceRecognizer recognizer(std::make_unique<ModelScanDescriber>(column_shift_options(backbone)),
                             policy);
  for (std::size_t i = 0; i < 15; ++i) {
    recognizer.add(simulation().scan(0, i), frames[i].T_world_sensor, frames[i].time);
  }
  const auto d = recognizer.process(turned, std::nullopt, 100.0);
  ASSERT_TRUE(d.candidate);
  ASSERT_TRUE(d.candidate->yaw_deg);
  EXPECT_LE(d.candidate->descriptor_distance, 2.0f);  // the aligned distance, in [0, 2]
  EXPECT_TRUE(d.accepted) << d.reason;
  EXPECT_EQ(d.registrations, 1);  // from the column yaw at once
  ASSERT_TRUE(d.verification);
  Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
  turn.linear() =
      Eigen::AngleAxisd(120.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const auto [meters, degrees] =
      pose_error(d.verification->T_candidate_query,
                 frames[static_cast<std::size_t>(d.candidate->id)].T_world_sensor.inverse() *
                     frames[19].T_world_sensor * turn);
  EXPECT_LT(meters, 0.5);
  EXPECT_LT(degrees, 2.0);
  // A BEV model searches the rotation of its image instead.
  ModelDescriberOptions bev = describer_options(backbone);
  bev.rerank.enabled = true;
  ModelScanDescriber bev_describer(bev);
  EXPECT_EQ(bev_describer.reranking().kind_name(), "bev_rotation");
  std::vector<float> bev_twin, bev_turned;
  bev_describer.describe_with_row(simulation().scan(0, 4), nullptr, bev_twin);
  bev_describer.describe_with_row(turned, nullptr, bev_turned);
  const auto bev_comparison = bev_describer.compare(bev_turned.data(), bev_twin.data());
  ASSERT_TRUE(bev_comparison.yaw_deg);
  EXPECT_LE(std::abs(std::remainder(*bev_comparison.yaw_deg - 120.0, 360.0)), 15.0)
      << *bev_comparison.yaw_deg;
}

TEST(PlaceRecognizer, SaveAndLoadGiveIdenticalAnswers) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir dir;
  LoopPolicy policy = gated_policy();
  policy.verification.method = VerificationMethod::kIcp;  // clouds are kept and saved too
  policy.verification.asynchronous = false;               // process() returns it verified
  PlaceRecognizer first(std::make_unique<ModelScanDescriber>(describer_options(backbone)), policy);
  const auto& frames = simulation().sessions()[0].frames;
  std::vector<std::vector<float>> descriptors;
  for (std::size_t i = 0; i < 20; ++i) {
    const auto scan = simulation().scan(0, i);
    descriptors.push_back(first.describe(scan));
    first.add(descriptors.back(), frames[i].T_world_sensor, frames[i].time,
              static_cast<std::int64_t>(i * 2), &scan);
  }
  first.add(descriptors[3], std::nullopt, frames[19].time + 0.5);  // an entry without a pose
  first.save(dir / "map");
  PlaceRecognizer second(std::make_unique<ModelScanDescriber>(describer_options(backbone)), policy);
  second.load(dir / "map");
  ASSERT_EQ(second.size(), 21u);
  for (std::int64_t id = 0; id < 21; ++id) {
    const MapEntry a = first.entry(id), b = second.entry(id);
    EXPECT_EQ(a.frame_id, b.frame_id);
    EXPECT_EQ(a.timestamp_s, b.timestamp_s);
    EXPECT_EQ(a.travelled_m, b.travelled_m);
    ASSERT_EQ(a.T_world_sensor.has_value(), b.T_world_sensor.has_value()) << id;
    if (a.T_world_sensor) {
      EXPECT_TRUE(a.T_world_sensor->isApprox(*b.T_world_sensor, 0.0));
    }
  }
  EXPECT_FALSE(second.entry(20).T_world_sensor);
  for (std::size_t q = 10; q < 20; ++q) {
    const QueryContext context{frames[q].time + 20.0, frames[q].T_world_sensor};
    const auto a = first.query(descriptors[q], context), b = second.query(descriptors[q], context);
    ASSERT_EQ(a.size(), b.size()) << q;
    for (std::size_t r = 0; r < a.size(); ++r) {
      EXPECT_EQ(a[r].id, b[r].id) << q;
      EXPECT_EQ(a[r].descriptor_distance, b[r].descriptor_distance) << q;
      EXPECT_EQ(a[r].gate_radius_m, b[r].gate_radius_m) << q;
    }
  }
  // New ids continue after the loaded ones; a verified process works on the loaded clouds.
  const auto decision =
      second.process(simulation().scan(0, 20), frames[20].T_world_sensor, frames[20].time + 20.0);
  EXPECT_EQ(decision.id, 21);
  ASSERT_TRUE(decision.candidate);
  EXPECT_TRUE(decision.verification.has_value());
}

TEST(ModelScanDescriber, ACheckpointTrainedOnOtherImagesIsRefused) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  ModelDescriberOptions options = describer_options(backbone);
  {
    model::PlaceModel trained(options.model, options.seed);
    trained.set_input({"bev", projection::settings_hash(options.preprocess, options.projection,
                                                        projection::ProjectionKind::kBev)});
    trained.save_checkpoint(work / "model.pt");
  }
  options.checkpoint = work / "model.pt";
  const ModelScanDescriber bev(options);  // the images it was trained on
  EXPECT_EQ(bev.identity().projection, "bev");
  EXPECT_EQ(bev.identity().backbone_checksum.size(), 16u);
  EXPECT_EQ(bev.identity().checkpoint_checksum.size(), 16u);
  ModelDescriberOptions range = options;
  range.kind = projection::ProjectionKind::kRange;
  EXPECT_THAT(lidarpr::testing::message_of([&] { ModelScanDescriber describer(range); }),
              HasSubstr("was trained on bev images, not on the range images described here"));
  ModelDescriberOptions wider = options;
  wider.projection.bev.half_extent = 30.0;
  EXPECT_THAT(lidarpr::testing::message_of([&] { ModelScanDescriber describer(wider); }),
              HasSubstr("made with other projection or preprocessing settings"));
}

Eigen::Isometry3d at_x(double x) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation().x() = x;
  return pose;
}

TEST(PlaceRecognizer, GatesFollowThePolicy) {
  LoopPolicy policy;
  policy.exclude_recent_s = 5.0;
  policy.radius_m = 15.0;
  policy.top_k = 100;
  PlaceRecognizer recognizer(std::make_unique<CentroidDescriber>(), policy);
  // Entries 0..9 at x = 0, 10, ..., 90, stamped 0..9 s; unit descriptors all alike but
  // id-ordered.
  for (int i = 0; i < 10; ++i) {
    const float a = 0.01f * static_cast<float>(i), norm = std::sqrt(1 + a * a);
    recognizer.add(std::vector<float>{1 / norm, a / norm, 0, 0}, at_x(10.0 * i), i);
  }
  const std::vector<float> query = {1, 0, 0, 0};
  const auto ids = [](const std::vector<Candidate>& candidates) {
    std::vector<std::int64_t> out;
    for (const auto& c : candidates) out.push_back(c.id);
    return out;
  };
  // At x = 0, t = 10: within 15 m are entries 0 and 1; both older than 5 s.
  EXPECT_EQ(ids(recognizer.query(query, {10.0, at_x(0)})), (std::vector<std::int64_t>{0, 1}));
  // At x = 65, t = 10: entries 5, 6, 7 lie within 15 m, but 6 and 7 are younger than 5 s.
  EXPECT_EQ(ids(recognizer.query(query, {10.0, at_x(65)})), (std::vector<std::int64_t>{5}));
  // Without a pose estimate the radius gate is off: every entry older than 5 s.
  EXPECT_EQ(ids(recognizer.query(query, {10.0, std::nullopt})),
            (std::vector<std::int64_t>{0, 1, 2, 3, 4, 5}));
  // The radius grows with the distance travelled since the candidate. Back at x = 0 after
  // entry 9 (x = 90), the odometry has travelled 180 m: entry j (x = 10 j, travelled 10 j)
  // gets 15 + 0.5 * (180 - 10 j), which reaches it up to j = 7; exclusion keeps j <= 5.
  LoopPolicy drifting = policy;
  drifting.drift_per_m = 0.5;
  const auto grown = recognizer.query(query, {10.0, at_x(0)}, drifting);
  EXPECT_EQ(ids(grown), (std::vector<std::int64_t>{0, 1, 2, 3, 4, 5}));
  EXPECT_DOUBLE_EQ(grown[0].gate_radius_m, 15.0 + 0.5 * 180.0);
  EXPECT_DOUBLE_EQ(grown[5].gate_radius_m, 15.0 + 0.5 * 130.0);
  EXPECT_DOUBLE_EQ(grown[3].pose_distance_m, 30.0);
  drifting.radius_m = 0;
  drifting.drift_per_m = 0.3;  // entry j: 0.3 * (180 - 10 j) >= 10 j up to j = 4
  EXPECT_EQ(ids(recognizer.query(query, {10.0, at_x(0)}, drifting)),
            (std::vector<std::int64_t>{0, 1, 2, 3, 4}));
  // A window of 7 s back from t = 10: entries stamped >= 3 s.
  LoopPolicy windowed = policy;
  windowed.radius_gate = false;
  windowed.window_s = 7.0;
  EXPECT_EQ(ids(recognizer.query(query, {10.0, at_x(0)}, windowed)),
            (std::vector<std::int64_t>{3, 4, 5}));
  // The last 8 entries excluded by count.
  LoopPolicy counted = windowed;
  counted.window_s = 0;
  counted.exclude_recent_s = 0;
  counted.exclude_recent_entries = 8;
  EXPECT_EQ(ids(recognizer.query(query, {10.0, at_x(0)}, counted)),
            (std::vector<std::int64_t>{0, 1}));
  counted.top_k = 1;
  EXPECT_EQ(ids(recognizer.query(query, {10.0, at_x(0)}, counted)), (std::vector<std::int64_t>{0}));
}

TEST(GeometricVerification, RecoversAKnownOffsetAndRejectsAnotherPlace) {
  const auto& s0 = simulation().sessions()[0].frames;
  const auto& s1 = simulation().sessions()[1].frames;
  VerificationConfig config;
  config.voxel_size_m = 0.3;
  config.max_correspondence_m = 2.0;
  config.max_iterations = 60;
  for (const auto method :
       {VerificationMethod::kIcp, VerificationMethod::kGicp, VerificationMethod::kFastGicp}) {
    config.method = method;
    const std::string name = method == VerificationMethod::kIcp    ? "icp"
                             : method == VerificationMethod::kGicp ? "gicp"
                                                                   : "fast_gicp";
    // Frame 4 of both sessions: the same stretch of road, 3.5 m apart, the world changed
    // a little (session 1: change 0.3). The start is the truth off by 0.6 m and 4 deg.
    const auto query = verification_cloud(simulation().scan(1, 4), config.voxel_size_m);
    const auto candidate = verification_cloud(simulation().scan(0, 4), config.voxel_size_m);
    const Eigen::Isometry3d truth = s0[4].T_world_sensor.inverse() * s1[4].T_world_sensor;
    ASSERT_GT((truth.translation()).norm(), 3.0);
    Eigen::Isometry3d start = truth;
    start.translate(Eigen::Vector3d(0.4, -0.45, 0.0));
    start.rotate(Eigen::AngleAxisd(4.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
    const auto result = verify(query, candidate, start, config);
    EXPECT_TRUE(result.accepted) << name << " overlap " << result.overlap << " fitness "
                                 << result.fitness;
    const auto [meters, degrees] = pose_error(result.T_candidate_query, truth);
    EXPECT_LT(meters, 0.3) << name;
    EXPECT_LT(degrees, 2.0) << name;
    // Another place: frame 9 of session 0 is 25 m further on.
    const auto elsewhere = verification_cloud(simulation().scan(0, 9), config.voxel_size_m);
    const auto wrong = verify(query, elsewhere, Eigen::Isometry3d::Identity(), config);
    EXPECT_FALSE(wrong.accepted) << name << " overlap " << wrong.overlap << " fitness "
                                 << wrong.fitness;
    EXPECT_LT(wrong.overlap, 0.5 * result.overlap) << name;
  }
}

// Clouds 500 m apart have no correspondence within 2 m: PCL's registration would print
// "Not enough correspondences found" to stderr; lidarpr reports it in the result instead.
TEST(GeometricVerification, ARegistrationWithoutCorrespondencesPrintsNothing) {
  VerificationConfig config;
  config.voxel_size_m = 0.3;
  config.max_correspondence_m = 2.0;
  const auto query = verification_cloud(simulation().scan(0, 4), config.voxel_size_m);
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(500, 0, 0);
  for (const auto method :
       {VerificationMethod::kIcp, VerificationMethod::kGicp, VerificationMethod::kFastGicp}) {
    config.method = method;
    ::testing::internal::CaptureStderr();
    const auto result = verify(query, query, far, config);
    const std::string printed = ::testing::internal::GetCapturedStderr();
    EXPECT_FALSE(result.accepted);
    EXPECT_EQ(result.overlap, 0.0);
    EXPECT_EQ(printed, "") << "PCL printed past lidarpr's logging";
  }
}

TEST(PlaceRecognizer, VerificationInProcessRejectsAWrongCandidate) {
  const auto& frames = simulation().sessions()[0].frames;
  LoopPolicy policy;
  policy.exclude_recent_s = 0;
  policy.radius_gate = false;
  policy.threshold = 4.0;
  policy.verification.method = VerificationMethod::kIcp;
  policy.verification.voxel_size_m = 0.3;
  policy.verification.max_correspondence_m = 2.0;
  policy.verification.asynchronous = false;
  PlaceRecognizer recognizer(std::make_unique<CentroidDescriber>(), policy);
  // The map holds frame 9, but the odometry (drifted) put it where frame 4 is; the query is
  // frame 4, 25 m from frame 9: the gates and the threshold let it through, the geometry
  // says no.
  recognizer.add(simulation().scan(0, 9), frames[4].T_world_sensor, 0.0);
  const auto decision = recognizer.process(simulation().scan(0, 4), frames[4].T_world_sensor, 1.0);
  ASSERT_TRUE(decision.candidate);
  ASSERT_TRUE(decision.verification);
  EXPECT_FALSE(decision.accepted);
  EXPECT_THAT(decision.reason, HasSubstr("verification: overlap "));
  // The same place again (frame 19 is frame 4's second-lap twin): accepted, relative pose
  // near the identity.
  const auto again = recognizer.process(simulation().scan(0, 19), frames[19].T_world_sensor, 2.0);
  ASSERT_TRUE(again.candidate);
  EXPECT_EQ(again.candidate->id, 1);
  EXPECT_TRUE(again.accepted) << again.reason;
  const auto [meters, degrees] =
      pose_error(again.verification->T_candidate_query,
                 frames[4].T_world_sensor.inverse() * frames[19].T_world_sensor);
  EXPECT_LT(meters, 0.3);
  EXPECT_LT(degrees, 2.0);
}

/// The map and queries of VerificationInProcessRejectsAWrongCandidate, verified with
/// fast_gicp: frame 9 stored at frame 4's pose estimate, then frames 4 (another place) and
/// 19 (frame 4's twin) processed.
LoopPolicy ungated_fast_gicp() {
  LoopPolicy policy;
  policy.exclude_recent_s = 0;
  policy.radius_gate = false;
  policy.threshold = 4.0;  // every candidate goes to verification
  policy.verification.method = VerificationMethod::kFastGicp;
  policy.verification.voxel_size_m = 0.3;
  return policy;
}

TEST(PlaceRecognizer, WhenTheNearestCandidateFailsVerificationTheNextIsTried) {
  const auto& frames = simulation().sessions()[0].frames;
  LoopPolicy policy = ungated_fast_gicp();
  policy.verification.asynchronous = false;
  // The nearest entry holds the query's own descriptor but frame 9's cloud (a look-alike,
  // 25 m away); the next holds frame 4's (frame 19's first-lap twin).
  const auto query = simulation().scan(0, 19);
  const auto run = [&](int max_candidates, int max_registrations) {
    policy.verification.max_candidates = max_candidates;
    policy.verification.max_registrations = max_registrations;
    PlaceRecognizer recognizer(std::make_unique<CentroidDescriber>(), policy);
    const auto look_alike = simulation().scan(0, 9);
    const auto twin = simulation().scan(0, 4);
    recognizer.add(recognizer.describe(query), frames[4].T_world_sensor, 0.0, 9, &look_alike);
    recognizer.add(recognizer.describe(twin), frames[4].T_world_sensor, 1.0, 4, &twin);
    return recognizer.process(query, frames[19].T_world_sensor, 2.0);
  };
  const auto only_the_nearest = run(1, 4);
  EXPECT_FALSE(only_the_nearest.accepted);
  EXPECT_EQ(only_the_nearest.candidate->id, 0);
  EXPECT_EQ(only_the_nearest.registrations, 1);
  const auto budget_spent = run(3, 1);  // one registration: the second candidate not reached
  EXPECT_FALSE(budget_spent.accepted);
  EXPECT_EQ(budget_spent.registrations, 1);
  const auto next = run(3, 4);
  EXPECT_TRUE(next.accepted) << next.reason;
  ASSERT_TRUE(next.candidate && next.verification);
  EXPECT_EQ(next.candidate->id, 1);
  EXPECT_EQ(next.candidate->frame_id, 4);
  EXPECT_EQ(next.registrations, 2);
  const auto [meters, degrees] =
      pose_error(next.verification->T_candidate_query,
                 frames[4].T_world_sensor.inverse() * frames[19].T_world_sensor);
  EXPECT_LT(meters, 0.3);
  EXPECT_LT(degrees, 2.0);
}

// A robot's threads on a map whose IVF trains in the background: the sensor's thread adds
// places past two trainings while another queries and a third saves; every query returns
// entries that exist, each save loads as a whole map, and the map ends with every place.
TEST(PlaceRecognizer, AnIvfTrainingInTheBackgroundServesOtherThreads) {
  TempDir work;
  LoopPolicy policy;
  policy.exclude_recent_s = 0;
  policy.radius_gate = false;
  policy.threshold = 4.0;
  PlaceRecognizer recognizer(std::make_unique<CentroidDescriber>(), policy,
                             MapIndexConfig{"IVF16,Flat", true});  // trains at 640, 2560
  constexpr int kPlaces = 4000;
  std::atomic<bool> done{false};
  std::atomic<int> bad_ids{0}, queries{0};
  std::thread querier([&] {
    Rng rng(7);
    while (!done) {
      const auto found =
          recognizer.query(lidarpr::testing::random_unit_vector(rng, 4), {1e9, std::nullopt});
      const auto size = static_cast<std::int64_t>(recognizer.size());  // never shrinks
      for (std::size_t r = 0; r < found.size(); ++r) {
        const bool ordered =
            r == 0 || found[r - 1].descriptor_distance <= found[r].descriptor_distance;
        bad_ids += found[r].id < 0 || found[r].id >= size || !ordered ? 1 : 0;
      }
      ++queries;
    }
  });
  std::thread saver([&] {
    for (int k = 0; k < 3 && !done; ++k) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      recognizer.save(work / fmt::format("map{}", k));
    }
  });
  Rng rng(11);
  for (int i = 0; i < kPlaces; ++i) {
    recognizer.add(lidarpr::testing::random_unit_vector(rng, 4), std::nullopt, i * 0.1);
  }
  done = true;
  querier.join();
  saver.join();
  EXPECT_EQ(recognizer.size(), static_cast<std::size_t>(kPlaces));
  EXPECT_EQ(bad_ids, 0);
  EXPECT_GT(queries, 0);
  for (int k = 0; k < 3; ++k) {
    if (!std::filesystem::exists(work / fmt::format("map{}", k))) continue;
    PlaceRecognizer loaded(std::make_unique<CentroidDescriber>(), policy,
                           MapIndexConfig{"IVF16,Flat", false});
    loaded.load(work / fmt::format("map{}", k));  // validated as a whole (each entry once)
    EXPECT_GT(loaded.size(), 0u);
  }
}

/// A re-ranking describer that finds every place alike: the same descriptor and row for
/// every scan, and the comparison's yaw 0, so candidates tie and come in id order, each
/// carrying a yaw (as Scan Context's or a re-ranked model's do).
class AlikeWithYawDescriber : public ScanDescriber {
 public:
  const DescriberIdentity& identity() const override { return identity_; }
  std::vector<float> describe(const data::Scan&, StageTimes*) override { return {1, 0, 0, 0}; }
  bank::RerankData reranking() const override {
    bank::RerankData data;
    data.kind = bank::RerankKind::kColumnShift;
    data.parameters = {{"candidates", 3.0}};  // candidates re-ranked by the comparison
    data.width = 4;
    return data;
  }
  std::vector<float> describe_with_row(const data::Scan& scan, StageTimes* times,
                                       std::vector<float>& row) override {
    row = describe(scan, times);
    return row;
  }
  PlaceComparison compare(const float*, const float*) const override { return {0.0f, 0.0}; }

 private:
  DescriberIdentity identity_{"alike-with-yaw", 4, "", "", "", ""};
};

// Without a pose estimate, a candidate's yaw is the one guess: the scan verifies at most
// max_registrations_from_yaw registrations (relocalisation's budget), nearest first; 0
// gives it the policy's max_registrations; a scan with an estimate keeps that budget.
TEST(PlaceRecognizer, WithoutAnEstimateTheYawBudgetBoundsTheRegistrations) {
  const auto& frames = simulation().sessions()[0].frames;
  LoopPolicy policy = ungated_fast_gicp();
  policy.verification.asynchronous = false;
  const auto run = [&](int from_yaw, const std::optional<Eigen::Isometry3d>& T_world_sensor) {
    policy.verification.max_registrations_from_yaw = from_yaw;
    PlaceRecognizer recognizer(std::make_unique<AlikeWithYawDescriber>(), policy);
    recognizer.add(simulation().scan(0, 9), frames[9].T_world_sensor, 0.0);  // another place
    recognizer.add(simulation().scan(0, 4), frames[4].T_world_sensor, 1.0);  // frame 19's twin
    return recognizer.process(simulation().scan(0, 19), T_world_sensor, 2.0);
  };
  const auto one = run(1, std::nullopt);
  EXPECT_FALSE(one.accepted);
  ASSERT_TRUE(one.candidate);
  EXPECT_EQ(one.candidate->id, 0);
  EXPECT_EQ(one.registrations, 1);
  EXPECT_THAT(one.reason, HasSubstr("verification"));
  const auto unbounded = run(0, std::nullopt);
  EXPECT_TRUE(unbounded.accepted) << unbounded.reason;
  ASSERT_TRUE(unbounded.candidate);
  EXPECT_EQ(unbounded.candidate->id, 1);
  EXPECT_EQ(unbounded.registrations, 2);  // one per candidate, from its yaw
  const auto with_estimate = run(1, frames[19].T_world_sensor);
  EXPECT_TRUE(with_estimate.accepted) << with_estimate.reason;
  EXPECT_EQ(with_estimate.registrations, 2);
  policy.verification.max_registrations_from_yaw = -1;
  EXPECT_THAT([&] { PlaceRecognizer(std::make_unique<AlikeWithYawDescriber>(), policy); },
              ThrowsError(HasSubstr("verification.max_registrations_from_yaw")));
}

TEST(PlaceRecognizer, EstimatesDriftedBeyondTheBasinAreNotTheInitialGuess) {
  const auto& frames = simulation().sessions()[0].frames;
  LoopPolicy policy = ungated_fast_gicp();
  policy.verification.max_correspondence_m = 2.0;
  policy.verification.asynchronous = false;
  // Frame 4 stored where the odometry had drifted it, 20 m off: the estimates' relative pose
  // is 20 m wrong. Trusted (no drift allowed), registration starts there and fails; with
  // drift_per_m the 20 m travelled since allow more than the basin, so it starts from zero
  // translation and finds the twin.
  Eigen::Isometry3d drifted = frames[4].T_world_sensor;
  drifted.translation() += Eigen::Vector3d(14.0, 14.0, 0.0);
  const auto run = [&](double drift_per_m) {
    policy.drift_per_m = drift_per_m;
    PlaceRecognizer recognizer(std::make_unique<CentroidDescriber>(), policy);
    recognizer.add(simulation().scan(0, 4), drifted, 0.0);
    return recognizer.process(simulation().scan(0, 19), frames[19].T_world_sensor, 1.0);
  };
  const auto trusted = run(0.0);
  EXPECT_FALSE(trusted.accepted);
  EXPECT_EQ(trusted.registrations, 1);
  const auto untrusted = run(1.0);
  ASSERT_TRUE(untrusted.candidate);
  EXPECT_GT(untrusted.candidate->travelled_since_m, 15.0);
  EXPECT_TRUE(untrusted.accepted) << untrusted.reason;
  const auto [meters, degrees] =
      pose_error(untrusted.verification->T_candidate_query,
                 frames[4].T_world_sensor.inverse() * frames[19].T_world_sensor);
  EXPECT_LT(meters, 0.3);
  EXPECT_LT(degrees, 2.0);
}

struct VerifiedRun {
  std::vector<LoopDecision> returned, delivered;
};
VerifiedRun run_verified(bool asynchronous, int queue_capacity = 8) {
  const auto& frames = simulation().sessions()[0].frames;
  LoopPolicy policy = ungated_fast_gicp();
  policy.verification.asynchronous = asynchronous;
  policy.verification.queue_capacity = queue_capacity;
  PlaceRecognizer recognizer(std::make_unique<CentroidDescriber>(), policy);
  recognizer.add(simulation().scan(0, 9), frames[4].T_world_sensor, 0.0);
  VerifiedRun run;
  run.returned.push_back(
      recognizer.process(simulation().scan(0, 4), frames[4].T_world_sensor, 1.0));
  run.returned.push_back(
      recognizer.process(simulation().scan(0, 19), frames[19].T_world_sensor, 2.0));
  recognizer.wait_verified();
  run.delivered = recognizer.take_verified();
  EXPECT_EQ(recognizer.pending_verifications(), 0u);
  return run;
}

TEST(PlaceRecognizer, AsynchronousVerificationDeliversWhatSynchronousDecides) {
  const VerifiedRun sync = run_verified(false), async = run_verified(true);
  ASSERT_EQ(sync.returned.size(), 2u);
  EXPECT_TRUE(sync.delivered.empty());  // nothing was pending
  EXPECT_FALSE(sync.returned[0].accepted);
  EXPECT_TRUE(sync.returned[1].accepted) << sync.returned[1].reason;
  // Asynchronous: process() returned both pending, unverified, not accepted ...
  for (const auto& d : async.returned) {
    EXPECT_TRUE(d.pending);
    EXPECT_FALSE(d.accepted);
    EXPECT_FALSE(d.verification);
    EXPECT_EQ(d.decided_ms, 0.0);
  }
  // ... and the worker delivered, in order, the decisions process() made synchronously, to
  // the last bit of the registration.
  ASSERT_EQ(async.delivered.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const auto& a = async.delivered[k];
    const auto& s = sync.returned[k];
    EXPECT_EQ(a.id, s.id);
    EXPECT_FALSE(a.pending);
    EXPECT_EQ(a.accepted, s.accepted);
    EXPECT_EQ(a.reason, s.reason);
    ASSERT_TRUE(a.verification && s.verification);
    EXPECT_TRUE(a.verification->T_candidate_query.isApprox(s.verification->T_candidate_query, 0.0));
    EXPECT_EQ(a.verification->overlap, s.verification->overlap);
    EXPECT_GE(a.decided_ms, async.returned[k].process_ms);
    EXPECT_GT(a.times.verify_ms, 0.0);
  }
}

TEST(PlaceRecognizer, AFullVerificationQueueRejectsTheNewCandidateAtOnce) {
  const auto& frames = simulation().sessions()[0].frames;
  LoopPolicy policy = ungated_fast_gicp();
  policy.verification.queue_capacity = 1;
  // The callback holds the worker on the first verified decision until released, so the
  // queue's state is known: one delivering, one waiting, the next one refused. (Declared
  // before the recognizer, whose destructor runs the queue, so they outlive it.)
  std::promise<void> release, entered;
  std::shared_future<void> released = release.get_future().share();
  std::future<void> first_delivery = entered.get_future();
  std::mutex mutex;
  std::vector<LoopDecision> received;
  PlaceRecognizer recognizer(std::make_unique<CentroidDescriber>(), policy);
  recognizer.set_on_verified([&](const LoopDecision& d) {
    {
      std::lock_guard lock(mutex);
      if (received.empty()) entered.set_value();
      received.push_back(d);
    }
    released.wait();
  });
  recognizer.add(simulation().scan(0, 4), frames[4].T_world_sensor, 0.0);
  std::vector<LoopDecision> returned;
  for (int k = 0; k < 3; ++k) {
    returned.push_back(
        recognizer.process(simulation().scan(0, 19), frames[19].T_world_sensor, 1.0 + k));
    if (k == 0) first_delivery.wait();  // the worker holds the first; the queue is empty
  }
  EXPECT_TRUE(returned[0].pending);
  EXPECT_TRUE(returned[1].pending);
  EXPECT_FALSE(returned[2].pending);
  EXPECT_FALSE(returned[2].accepted);
  EXPECT_THAT(returned[2].reason, HasSubstr("verification queue full (1 waiting)"));
  EXPECT_EQ(returned[2].decided_ms, returned[2].process_ms);
  release.set_value();
  recognizer.wait_verified();
  EXPECT_TRUE(recognizer.take_verified().empty());  // the callback took them
  ASSERT_EQ(received.size(), 2u);
  EXPECT_EQ(received[0].id, returned[0].id);
  EXPECT_EQ(received[1].id, returned[1].id);
  EXPECT_TRUE(received[0].accepted) << received[0].reason;
}

TEST(PlaceRecognizer, DestroyingItDeliversTheQueuedVerifications) {
  const auto& frames = simulation().sessions()[0].frames;
  const LoopPolicy policy = ungated_fast_gicp();
  std::vector<std::int64_t> delivered;
  {
    PlaceRecognizer recognizer(std::make_unique<CentroidDescriber>(), policy);
    recognizer.set_on_verified([&](const LoopDecision& d) { delivered.push_back(d.id); });
    recognizer.add(simulation().scan(0, 4), frames[4].T_world_sensor, 0.0);
    for (int k = 0; k < 3; ++k) {
      recognizer.process(simulation().scan(0, 19), frames[19].T_world_sensor, 1.0 + k);
    }
  }
  EXPECT_EQ(delivered, (std::vector<std::int64_t>{1, 2, 3}));
}

TEST(PlaceRecognizer, ACallbackThatThrowsIsLoggedAndDeliveryGoesOn) {
  const auto& frames = simulation().sessions()[0].frames;
  std::vector<std::int64_t> delivered;
  PlaceRecognizer recognizer(std::make_unique<CentroidDescriber>(), ungated_fast_gicp());
  recognizer.set_on_verified([&](const LoopDecision& d) {
    delivered.push_back(d.id);
    if (d.id == 1) throw std::runtime_error("the SLAM back end refused the edge");
  });
  recognizer.add(simulation().scan(0, 4), frames[4].T_world_sensor, 0.0);
  for (int k = 0; k < 2; ++k) {
    recognizer.process(simulation().scan(0, 19), frames[19].T_world_sensor, 1.0 + k);
  }
  recognizer.wait_verified();
  EXPECT_EQ(delivered, (std::vector<std::int64_t>{1, 2}));
  // A queue bound changed between scans applies to the next submission, nothing is lost.
  LoopPolicy tighter = recognizer.policy();
  tighter.verification.queue_capacity = 2;
  recognizer.set_policy(tighter);
  recognizer.process(simulation().scan(0, 19), frames[19].T_world_sensor, 3.0);
  recognizer.set_on_verified({});  // back to polling, once the running callback is done
  recognizer.process(simulation().scan(0, 19), frames[19].T_world_sensor, 4.0);
  recognizer.wait_verified();
  const auto polled = recognizer.take_verified();
  ASSERT_EQ(delivered.size() + polled.size(), 4u);
  EXPECT_EQ(polled.back().id, 4);
  tighter.verification.queue_capacity = 0;
  EXPECT_THAT([&] { recognizer.set_policy(tighter); },
              ThrowsError(HasSubstr("verification.queue_capacity")));
}

TEST(PlaceRecognizer, LoadWaitsForTheQueuedVerifications) {
  const auto& frames = simulation().sessions()[0].frames;
  TempDir dir;
  PlaceRecognizer recognizer(std::make_unique<CentroidDescriber>(), ungated_fast_gicp());
  recognizer.add(simulation().scan(0, 4), frames[4].T_world_sensor, 0.0);
  recognizer.save(dir / "map");
  for (int k = 0; k < 3; ++k) {
    recognizer.process(simulation().scan(0, 19), frames[19].T_world_sensor, 1.0 + k);
  }
  recognizer.load(dir / "map");  // the three verdicts are delivered first, on the old map
  EXPECT_EQ(recognizer.pending_verifications(), 0u);
  const auto delivered = recognizer.take_verified();
  ASSERT_EQ(delivered.size(), 3u);
  for (const auto& d : delivered) EXPECT_TRUE(d.accepted) << d.reason;
  EXPECT_EQ(recognizer.size(), 1u);
}

TEST(PlaceRecognizer, BadInputsAreErrorsAndLeaveTheStateUnchanged) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir dir;
  const auto& frames = simulation().sessions()[0].frames;
  PlaceRecognizer recognizer(std::make_unique<ModelScanDescriber>(describer_options(backbone)),
                             gated_policy());
  recognizer.process(simulation().scan(0, 0), frames[0].T_world_sensor, frames[0].time);
  recognizer.process(simulation().scan(0, 1), frames[1].T_world_sensor, frames[1].time);
  const auto descriptor = recognizer.describe(simulation().scan(0, 2));
  const auto unchanged = [&] { EXPECT_EQ(recognizer.size(), 2u); };

  EXPECT_THAT([&] { recognizer.process(data::Scan{}, frames[2].T_world_sensor, frames[2].time); },
              ThrowsError(HasSubstr("cannot describe an empty scan")));
  unchanged();
  Eigen::Isometry3d nan_pose = frames[2].T_world_sensor;
  nan_pose.translation().x() = std::nan("");
  EXPECT_THAT([&] { recognizer.process(simulation().scan(0, 2), nan_pose, frames[2].time); },
              ThrowsError(HasSubstr("non-finite")));
  unchanged();
  EXPECT_THAT([&] { recognizer.add(descriptor, frames[2].T_world_sensor, frames[0].time); },
              ThrowsError(HasSubstr("goes back in time")));
  unchanged();
  EXPECT_THAT(
      [&] {
        recognizer.add({1, 2, 3}, frames[2].T_world_sensor, frames[2].time);
      },
      ThrowsError(HasSubstr("a descriptor of 3 values cannot join a map of ")));
  EXPECT_THAT(
      [&] {
        recognizer.query({1, 2, 3}, {frames[2].time, std::nullopt});
      },
      ThrowsError(HasSubstr("a query descriptor of 3 values")));
  unchanged();
  // Descriptors that mean nothing: a zero one would match a zero query at distance 0, a
  // non-unit one give distances outside [0, 4].
  const std::vector<float> zeros(descriptor.size(), 0.0f);
  std::vector<float> scaled = descriptor, not_finite = descriptor;
  for (float& v : scaled) v *= 3.0f;
  not_finite[5] = std::numeric_limits<float>::infinity();
  EXPECT_THAT([&] { recognizer.add(zeros, std::nullopt, frames[2].time); },
              ThrowsError(HasSubstr("the descriptor added is all zeros")));
  EXPECT_THAT(
      [&] { recognizer.add(scaled, std::nullopt, frames[2].time); },
      ThrowsError(HasSubstr("the descriptor added has L2 norm 3, but "
                            "dinov3-mean_std-bev-untrained descriptors are L2-normalised")));
  EXPECT_THAT([&] { recognizer.add(not_finite, std::nullopt, frames[2].time); },
              ThrowsError(HasSubstr("the descriptor added holds inf at 5")));
  EXPECT_THAT(
      [&] {
        recognizer.query(scaled, {frames[2].time, std::nullopt});
      },
      ThrowsError(HasSubstr("the query descriptor has L2 norm 3")));
  EXPECT_THAT(
      [&] {
        recognizer.query(zeros, {frames[2].time, std::nullopt}, gated_policy());
      },
      ThrowsError(HasSubstr("the query descriptor is all zeros")));
  unchanged();
  LoopPolicy no_threshold = gated_policy();
  no_threshold.threshold.reset();
  recognizer.set_policy(no_threshold);
  EXPECT_THAT([&] { recognizer.process(simulation().scan(0, 2), std::nullopt, frames[2].time); },
              ThrowsError(HasSubstr("needs an acceptance threshold")));
  unchanged();
  LoopPolicy bad = gated_policy();
  bad.radius_m = -1;
  EXPECT_THAT([&] { recognizer.set_policy(bad); }, ThrowsError(HasSubstr("loop.policy.radius_m")));
  // Voxels the grid cannot hold a scan with: every cloud would be empty, every verification
  // failed for a reason that is not what happened.
  bad = gated_policy();
  bad.verification.method = VerificationMethod::kFastGicp;
  bad.verification.voxel_size_m = 1e-6;
  EXPECT_THAT([&] { recognizer.set_policy(bad); },
              ThrowsError(HasSubstr("loop.policy.verification.voxel_size_m: got 1e-06, expected 0 "
                                    "(every point) or >= 0.001 m")));

  // A map of another model: another head (and dimension), or other projection settings.
  recognizer.save(dir / "map");
  auto other = describer_options(backbone);
  other.projection.bev.half_extent = 30.0;
  PlaceRecognizer elsewhere(std::make_unique<ModelScanDescriber>(other), gated_policy());
  elsewhere.add(descriptor, std::nullopt, 100.0);
  EXPECT_THAT([&] { elsewhere.load(dir / "map"); },
              ThrowsError(HasSubstr("was made by another model: projection settings ")));
  EXPECT_EQ(elsewhere.size(), 1u);
  // The same backbone and head in int8: descriptors close to the map's, but not the same.
  auto int8 = describer_options(backbone);
  int8.model.precision = model::Precision::kInt8;
  PlaceRecognizer quantized(std::make_unique<ModelScanDescriber>(int8), gated_policy());
  EXPECT_EQ(quantized.describer().name, "dinov3-mean_std-bev-untrained-int8");
  EXPECT_THAT([&] { quantized.load(dir / "map"); },
              ThrowsError(HasSubstr("describer 'dinov3-mean_std-bev-untrained' (this recognizer: "
                                    "'dinov3-mean_std-bev-untrained-int8')")));
  PlaceRecognizer centroid(std::make_unique<CentroidDescriber>(), gated_policy());
  EXPECT_THAT([&] { centroid.load(dir / "map"); },
              ThrowsError(HasSubstr("describer 'dinov3-mean_std-bev-untrained' (this recognizer: "
                                    "'centroid'); descriptor dimension ")));
  EXPECT_THAT([&] { centroid.load(dir / "absent"); }, ThrowsError(HasSubstr("absent")));
}

}  // namespace
}  // namespace lidarpr::recognition
