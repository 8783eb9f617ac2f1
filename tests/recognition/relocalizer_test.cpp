// Relocalisation in a prior map: a session whose pose estimates are in its own frame,
// located by its first verified match, then gated in the map's frame. The tiny simulated
// world's first lap is the prior map, its second lap (the same places) the new session.
#include "recognition/relocalizer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "recognition/centroid_describer.h"
#include "recognition/place_recognizer.h"
#include "sim/simulator.h"
#include "support/error_matchers.h"
#include "support/pose_errors.h"
#include "support/tiny_world.h"
#include "support/turned_scan.h"

namespace lidarpr::recognition {
namespace {

using lidarpr::testing::CentroidDescriber;
using lidarpr::testing::pose_error;
using lidarpr::testing::ThrowsError;
using ::testing::HasSubstr;

const sim::Simulation& simulation() {
  static const sim::Simulation simulation(lidarpr::testing::tiny_two_session_world(), 5);
  return simulation;
}
const std::vector<sim::FramePose>& frames() {
  return simulation().sessions()[0].frames;
}
constexpr std::size_t kLap = 15;  // frames per lap: frame i + 15 revisits frame i

LoopPolicy relocalizing_policy() {
  LoopPolicy policy;
  policy.exclude_recent_s = 100;  // the session's own scans are never candidates
  policy.radius_m = 8.0;
  policy.threshold = 4.0;  // every candidate goes to verification
  policy.verification.method = VerificationMethod::kFastGicp;
  policy.verification.voxel_size_m = 0.3;
  policy.verification.asynchronous = false;
  return policy;
}

/// A recognizer holding the first lap at its true poses (the map's frame is the world's),
/// stamped 0 .. 14 s.
std::unique_ptr<PlaceRecognizer> prior_map(const LoopPolicy& policy) {
  auto recognizer =
      std::make_unique<PlaceRecognizer>(std::make_unique<CentroidDescriber>(), policy);
  for (std::size_t i = 0; i < kLap; ++i) {
    recognizer->add(simulation().scan(0, i), frames()[i].T_world_sensor, static_cast<double>(i),
                    static_cast<std::int64_t>(i));
  }
  return recognizer;
}

/// The second lap's scan k in the session's own frame: its first pose is the identity.
Eigen::Isometry3d session_pose(std::size_t k) {
  return frames()[kLap].T_world_sensor.inverse() * frames()[kLap + k].T_world_sensor;
}

TEST(Relocalizer, LocatesASessionThatSharesNoFrameWithTheMap) {
  auto recognizer = prior_map(relocalizing_policy());
  Relocalizer relocalizer(*recognizer);
  EXPECT_EQ(relocalizer.prior_entries(), 15);
  EXPECT_FALSE(relocalizer.located());
  EXPECT_FALSE(relocalizer.to_map(Eigen::Isometry3d::Identity()));
  std::vector<LoopDecision> decisions;
  for (std::size_t k = 0; k < kLap; ++k) {
    decisions.push_back(relocalizer.process(simulation().scan(0, kLap + k), session_pose(k),
                                            1000.0 + static_cast<double>(k)));
  }
  // The first scan searched the whole map (no gate: its estimate is in another frame) and
  // its verified match to its first-lap twin located the session.
  const LoopDecision& first = decisions[0];
  ASSERT_TRUE(first.accepted) << first.reason;
  EXPECT_EQ(first.candidate->id, 0);
  EXPECT_TRUE(std::isnan(first.candidate->gate_radius_m));
  ASSERT_TRUE(relocalizer.located());
  EXPECT_EQ(relocalizer.located_by(), 15);
  // The session's frame in the map's is where its first scan truly was.
  const auto [meters, degrees] =
      pose_error(*relocalizer.T_map_session(), frames()[kLap].T_world_sensor);
  EXPECT_LT(meters, 0.3);
  EXPECT_LT(degrees, 1.0);
  // From then on the scans are gated in the map's frame (a first-lap place within the
  // radius of where the session's frame puts them) and register onto it right; their
  // entries lie in the map's frame, the first one (added before location) moved there.
  for (std::size_t k = 1; k < kLap; ++k) {
    const LoopDecision& d = decisions[k];
    ASSERT_TRUE(d.candidate) << k;
    EXPECT_LE(d.candidate->pose_distance_m, d.candidate->gate_radius_m) << k;
    const double true_distance =
        (frames()[static_cast<std::size_t>(d.candidate->id)].T_world_sensor.translation() -
         frames()[kLap + k].T_world_sensor.translation())
            .norm();
    EXPECT_NEAR(d.candidate->pose_distance_m, true_distance, 0.5) << k;
    ASSERT_TRUE(d.accepted) << k << ": " << d.reason;
    const auto [m, deg] =
        pose_error(d.verification->T_candidate_query,
                   frames()[static_cast<std::size_t>(d.candidate->id)].T_world_sensor.inverse() *
                       frames()[kLap + k].T_world_sensor);
    EXPECT_LT(m, 0.5) << k;
    EXPECT_LT(deg, 2.0) << k;
  }
  for (const std::size_t k : {std::size_t{0}, kLap - 1}) {
    const auto entry = recognizer->entry(static_cast<std::int64_t>(kLap + k));
    ASSERT_TRUE(entry.T_world_sensor) << k;
    EXPECT_LT(
        (entry.T_world_sensor->translation() - frames()[kLap + k].T_world_sensor.translation())
            .norm(),
        0.5)
        << k;
  }
}

TEST(Relocalizer, WithConfirmationsTheFrameWaitsForMatchesThatAgree) {
  auto recognizer = prior_map(relocalizing_policy());
  RelocalizationConfig config;
  config.confirmations = 2;
  Relocalizer relocalizer(*recognizer, config);
  const auto first = relocalizer.process(simulation().scan(0, kLap), session_pose(0), 1000.0);
  EXPECT_TRUE(first.accepted) << first.reason;
  EXPECT_FALSE(relocalizer.located());  // one match is a hypothesis
  const auto second = relocalizer.process(simulation().scan(0, kLap + 1), session_pose(1), 1001.0);
  EXPECT_TRUE(second.accepted) << second.reason;
  EXPECT_TRUE(std::isnan(second.candidate->gate_radius_m));  // still searched everywhere
  ASSERT_TRUE(relocalizer.located());
  EXPECT_EQ(relocalizer.located_by(), 16);
  EXPECT_LT(pose_error(*relocalizer.T_map_session(), frames()[kLap].T_world_sensor).first, 0.3);
  // Both session entries were moved into the map's frame.
  for (const std::int64_t id : {15, 16}) {
    ASSERT_TRUE(recognizer->entry(id).T_world_sensor) << id;
  }
}

TEST(Relocalizer, VerifiedDecisionsDeliveredLaterLocateTheSession) {
  LoopPolicy policy = relocalizing_policy();
  policy.verification.asynchronous = true;
  auto recognizer = prior_map(policy);
  Relocalizer relocalizer(*recognizer);
  const auto pending = relocalizer.process(simulation().scan(0, kLap), session_pose(0), 1000.0);
  EXPECT_TRUE(pending.pending);
  recognizer->wait_verified();
  EXPECT_FALSE(relocalizer.located());  // the verdict has not been observed yet
  bool located = false;
  for (const auto& verified : recognizer->take_verified()) located |= relocalizer.observe(verified);
  EXPECT_TRUE(located);
  ASSERT_TRUE(relocalizer.located());
  EXPECT_LT(pose_error(*relocalizer.T_map_session(), frames()[kLap].T_world_sensor).first, 0.3);
  ASSERT_TRUE(recognizer->entry(15).T_world_sensor);
}

TEST(Relocalizer, WithoutEstimatesOrAYawAReversedRevisitIsRegisteredTurnedAround) {
  // The twin of map frame 4, seen by a sensor turned 180 degrees at the same place: no pose
  // estimate and no yaw from the describer, so verification tries the same heading, then
  // the reverse one.
  LoopPolicy policy = relocalizing_policy();
  PlaceRecognizer recognizer(std::make_unique<CentroidDescriber>(), policy);
  const auto map_scan = simulation().scan(0, 4);
  recognizer.add(recognizer.describe(map_scan), frames()[4].T_world_sensor, 0.0, 4, &map_scan);
  const data::Scan turned = lidarpr::testing::turned_scan(simulation().scan(0, kLap + 4), 180.0);
  const auto d = recognizer.process(turned, std::nullopt, 1000.0);
  ASSERT_TRUE(d.verification);
  EXPECT_TRUE(d.accepted) << d.reason;
  EXPECT_EQ(d.registrations, 2);
  Eigen::Isometry3d half_turn = Eigen::Isometry3d::Identity();
  half_turn.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Isometry3d truth = frames()[4].T_world_sensor.inverse() *
                                  frames()[kLap + 4].T_world_sensor * half_turn.inverse();
  const auto [meters, degrees] = pose_error(d.verification->T_candidate_query, truth);
  EXPECT_LT(meters, 0.3);
  EXPECT_LT(degrees, 2.0);
}

TEST(Relocalizer, BadInputsAreErrors) {
  auto recognizer = prior_map(relocalizing_policy());
  RelocalizationConfig config;
  config.confirmations = 0;
  EXPECT_THAT([&] { Relocalizer r(*recognizer, config); },
              ThrowsError(HasSubstr("loop.relocalization.confirmations")));
  config = {};
  config.agreement_deg = 200;
  EXPECT_THAT([&] { Relocalizer r(*recognizer, config); },
              ThrowsError(HasSubstr("loop.relocalization.agreement_deg")));
  Relocalizer relocalizer(*recognizer);
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.translation().x() = std::nan("");
  EXPECT_THAT([&] { relocalizer.process(simulation().scan(0, kLap), bad, 1000.0); },
              ThrowsError(HasSubstr("non-finite")));
  EXPECT_EQ(recognizer->size(), kLap);  // nothing was added
  // A decision that is not one of the session's scans.
  LoopDecision foreign;
  foreign.id = 40;
  foreign.accepted = true;
  foreign.candidate = Candidate{};
  foreign.candidate->id = 2;
  foreign.verification = VerificationResult{};
  EXPECT_THAT([&] { relocalizer.observe(foreign); },
              ThrowsError(HasSubstr("not one of this session's scans")));
  // set_poses on entries the map does not hold.
  EXPECT_THAT(
      [&] {
        recognizer->set_poses(14, {Eigen::Isometry3d::Identity(), bad});
      },
      ThrowsError(HasSubstr("do not exist")));
  EXPECT_THAT(
      [&] {
        recognizer->set_poses(13, {Eigen::Isometry3d::Identity(), bad});
      },
      ThrowsError(HasSubstr("entry 14 holds a non-finite value")));
  EXPECT_LT((recognizer->entry(13).T_world_sensor->translation() -
             frames()[13].T_world_sensor.translation())
                .norm(),
            1e-9);  // unchanged
}

TEST(PlaceMap, SetPosesMovesEntriesUnderTheRadiusGate) {
  LoopPolicy policy;
  policy.exclude_recent_s = 0;
  policy.radius_m = 5.0;
  PlaceRecognizer recognizer(std::make_unique<CentroidDescriber>(), policy);
  const auto scan = simulation().scan(0, 0);
  const auto descriptor = recognizer.describe(scan);
  recognizer.add(descriptor, std::nullopt, 0.0);
  recognizer.add(descriptor, std::nullopt, 1.0);
  const auto at = [](double x) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation().x() = x;
    return T;
  };
  const QueryContext near_100{10.0, at(100.0)};
  EXPECT_TRUE(recognizer.query(descriptor, near_100).empty());  // no poses: gated out
  recognizer.set_poses(0, {at(100.0), at(130.0)});
  const auto found = recognizer.query(descriptor, near_100);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].id, 0);
  EXPECT_DOUBLE_EQ(recognizer.entry(1).travelled_m, 30.0);  // accumulated from the new poses
}

}  // namespace
}  // namespace lidarpr::recognition
