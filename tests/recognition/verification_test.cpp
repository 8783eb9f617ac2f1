// Geometric verification on the 17 real KITTI 00 loop pairs of ../shared: lidarpr's GICP
// against the pairs' reference relative pose (SemanticKITTI-style poses) and against PCL's
// GICP on the same clouds, from the official poses' relative pose and from guesses off by
// 1.5 m / 0.5 m / 5 deg; and the voxel grid and plane normals against direct computations.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <tuple>

#include "core/atomic_file.h"
#include "core/build_features.h"
#include "core/rng.h"
#include "projection/cache_key.h"
#include "projection/column_alignment.h"
#include "projection/pipeline.h"
#include "recognition/geometric_verification.h"
#include "recognition/gicp.h"
#include "recognition/place_recognizer.h"
#include "recognition/scan_context_scan_describer.h"
#include "scancontext/scan_context.h"
#include "support/error_matchers.h"
#include "support/kitti_loop_pairs.h"
#include "support/test_support.h"

namespace lidarpr::recognition {
namespace {

using lidarpr::testing::planar_error;
using lidarpr::testing::pose_error;
using lidarpr::testing::ThrowsError;
using ::testing::HasSubstr;

struct PreparedPair {
  std::string name;
  VerificationCloud query, candidate;
  Eigen::Isometry3d reference, from_official_poses;
};

VerificationConfig fast_gicp() {
  VerificationConfig config;  // the defaults a user gets, at 0.5 m voxels
  config.method = VerificationMethod::kFastGicp;
  return config;
}

const std::vector<PreparedPair>& prepared_pairs(const std::filesystem::path& shared) {
  static const std::vector<PreparedPair> pairs = [&] {
    std::vector<PreparedPair> out;
    for (auto& pair : lidarpr::testing::read_kitti_loop_pairs(shared)) {
      PreparedPair p;
      p.name = pair.candidate_frame + "-" + pair.query_frame;
      p.query = verification_cloud(pair.query, fast_gicp().voxel_size_m);
      p.candidate = verification_cloud(pair.candidate, fast_gicp().voxel_size_m);
      prepare_for_registration(p.query, fast_gicp());
      prepare_for_registration(p.candidate, fast_gicp());
      p.reference = pair.reference;
      p.from_official_poses = pair.from_official_poses;
      out.push_back(std::move(p));
    }
    return out;
  }();
  return pairs;
}

TEST(FastGicp, RecoversTheReferencePoseOfEveryRealLoopPair) {
  LIDARPR_REQUIRE_SHARED(shared);
  const auto& pairs = prepared_pairs(shared);
  ASSERT_EQ(pairs.size(), 17u);
  for (const auto& pair : pairs) {
    // The official poses start some pairs more than a metre off (their inlier share in the
    // pairs file is 0.07-0.15 against 0.68-0.95 for the reference poses).
    const auto result = verify(pair.query, pair.candidate, pair.from_official_poses, fast_gicp());
    EXPECT_TRUE(result.accepted) << pair.name << " overlap " << result.overlap << " fitness "
                                 << result.fitness;
    // The bound is 0.3 m / 1 deg; the pairs come out within 0.07 m / 0.25 deg, so a
    // tighter one catches a regression that the would let through.
    const auto error = planar_error(result.T_candidate_query, pair.reference);
    EXPECT_LT(error.translation_m, 0.1) << pair.name;
    EXPECT_LT(error.yaw_deg, 0.35) << pair.name;
  }
}

TEST(FastGicp, ConvergesFromGuessesOffBy1p5mAnd0p5mAnd5Degrees) {
  LIDARPR_REQUIRE_SHARED(shared);
  for (const auto& pair : prepared_pairs(shared)) {
    for (const double sx : {-1.0, 1.0}) {
      for (const double sy : {-1.0, 1.0}) {
        for (const double syaw : {-1.0, 1.0}) {
          Eigen::Isometry3d guess = pair.reference;
          guess.pretranslate(Eigen::Vector3d(1.5 * sx, 0.5 * sy, 0.0));
          guess.prerotate(Eigen::AngleAxisd(syaw * 5.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
          const auto result = verify(pair.query, pair.candidate, guess, fast_gicp());
          const auto error = planar_error(result.T_candidate_query, pair.reference);
          const auto from = ::testing::Message()
                            << pair.name << " " << sx << " " << sy << " " << syaw;
          EXPECT_TRUE(result.accepted) << from;
          EXPECT_LT(error.translation_m, 0.1) << from;
          EXPECT_LT(error.yaw_deg, 0.35) << from;
        }
      }
    }
  }
}

/// How many of the real pairs land within 0.3 m / 1 deg (the bound) from their
/// reference moved by (dx, dy, dyaw), with `coarse_voxels_m`.
int landed_from(const std::vector<PreparedPair>& pairs, double dx, double dy, double dyaw_deg,
                const std::vector<double>& coarse_voxels_m) {
  auto config = fast_gicp();
  config.coarse_voxels_m = coarse_voxels_m;
  int landed = 0;
  for (const auto& pair : pairs) {
    Eigen::Isometry3d guess = pair.reference;
    guess.pretranslate(Eigen::Vector3d(dx, dy, 0.0));
    guess.prerotate(Eigen::AngleAxisd(dyaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
    const auto result = verify(pair.query, pair.candidate, guess, config);
    const auto error = planar_error(result.T_candidate_query, pair.reference);
    landed += result.accepted && error.translation_m <= 0.3 && error.yaw_deg <= 1.0 ? 1 : 0;
  }
  return landed;
}

// Coarse to fine (loop.policy.verification.coarse_voxels_m): the basin of guesses metres and
// tens of degrees off, which one registration at 0.5 m does not reach (measured: 15 / 17 from
// 3 m / 1 m / 15 deg, 1 / 17 from 5 m / 30 deg).
TEST(FastGicp, CoarseToFineLandsTheRealPairsFromGuessesMetresAndTensOfDegreesOff) {
  LIDARPR_REQUIRE_SHARED(shared);
  const auto& pairs = prepared_pairs(shared);
  const std::vector<double> levels = {4.0, 2.0, 1.0};
  EXPECT_LE(landed_from(pairs, 5.0, 0.0, 30.0, {}), 4);
  EXPECT_GE(landed_from(pairs, 3.0, 1.0, 15.0, levels), 16);
  EXPECT_GE(landed_from(pairs, -3.0, -1.0, -15.0, levels), 16);
  EXPECT_GE(landed_from(pairs, 5.0, 0.0, 30.0, levels), 15);
  EXPECT_GE(landed_from(pairs, 0.0, -5.0, -30.0, levels), 15);
  // And a wrong place from the identity (pose estimates that put it here) stays rejected.
  auto config = fast_gicp();
  config.coarse_voxels_m = levels;
  const auto wrong =
      verify(pairs[0].query, pairs[11].candidate, Eigen::Isometry3d::Identity(), config);
  EXPECT_FALSE(wrong.accepted) << "overlap " << wrong.overlap;
  EXPECT_LT(wrong.overlap, 0.4);
}

// A revisit without a usable pose estimate (another session, a kidnapped robot): the start
// is Scan Context's yaw (scancontext::relative_yaw_deg, within 3.1 deg on these pairs) and
// no translation, though the pairs lie 0.4-4.4 m apart.
TEST(FastGicp, VerifiesEveryRealPairFromScanContextsYawAlone) {
  LIDARPR_REQUIRE_SHARED(shared);
  const auto raw = lidarpr::testing::read_kitti_loop_pairs(shared);
  const auto& pairs = prepared_pairs(shared);
  const scancontext::ScanContextConfig sc;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const double yaw = scancontext::relative_yaw_deg(
        scancontext::distance(scancontext::make_scan_context(raw[k].query, sc),
                              scancontext::make_scan_context(raw[k].candidate, sc), sc),
        sc);
    Eigen::Isometry3d guess = Eigen::Isometry3d::Identity();
    guess.linear() =
        Eigen::AngleAxisd(yaw * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const auto result = verify(pairs[k].query, pairs[k].candidate, guess, fast_gicp());
    const auto error = planar_error(result.T_candidate_query, pairs[k].reference);
    EXPECT_TRUE(result.accepted) << pairs[k].name << " from yaw " << yaw;
    EXPECT_LT(error.translation_m, 0.1) << pairs[k].name;
    EXPECT_LT(error.yaw_deg, 0.35) << pairs[k].name;
  }
}

// The same from the column shift of the range and the polar image (projection/column_alignment.h,
// within 5.5 and 2.9 deg of these pairs' yaw): the yaw a range or polar model gives with
// rerank.enabled.
TEST(FastGicp, VerifiesEveryRealPairFromTheColumnShiftsYawAlone) {
  LIDARPR_REQUIRE_SHARED(shared);
  const auto raw = lidarpr::testing::read_kitti_loop_pairs(shared);
  const auto& pairs = prepared_pairs(shared);
  const projection::ColumnAlignmentConfig alignment;
  for (const auto kind : {projection::ProjectionKind::kRange, projection::ProjectionKind::kPolar}) {
    projection::ProjectionConfig config;
    config.polar.extent = projection::Extent::kFixed;
    const projection::ScanProjector projector({}, projection::only_enabled(config, kind),
                                              data::sensor_model_preset("hdl64e"));
    const auto signature = [&](const data::Scan& scan) {
      const auto image = projector.project(scan).front();
      return projection::column_signature(image.data.data(), image.channels, image.height,
                                          image.width, alignment);
    };
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const auto q = signature(raw[k].query), c = signature(raw[k].candidate);
      const int channels =
          static_cast<int>(q.size() / projection::column_signature_size(alignment, 1));
      const double yaw = projection::shift_to_yaw_deg(
          projection::align_columns(q.data(), c.data(), alignment, channels).shift, alignment,
          kind);
      Eigen::Isometry3d guess = Eigen::Isometry3d::Identity();
      guess.linear() =
          Eigen::AngleAxisd(yaw * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const auto result = verify(pairs[k].query, pairs[k].candidate, guess, fast_gicp());
      const auto error = planar_error(result.T_candidate_query, pairs[k].reference);
      const auto name = projection::projection_name(kind);
      EXPECT_TRUE(result.accepted) << name << " " << pairs[k].name << " from yaw " << yaw;
      EXPECT_LT(error.translation_m, 0.1) << name << " " << pairs[k].name;
      EXPECT_LT(error.yaw_deg, 0.35) << name << " " << pairs[k].name;
    }
  }
}

// The same through the recognizer, as a kidnapped robot meets it: Scan Context describes
// (ring key, re-ranked by the shifted distance of the full matrices), no scan has a pose
// estimate, and the verification starts from Scan Context's yaw at zero translation. Each
// pair's candidate is in a map with two other places of the sequence.
TEST(ScanContextRecognizer, ClosesEveryRealPairWithoutPoseEstimates) {
  LIDARPR_REQUIRE_SHARED(shared);
  const auto raw = lidarpr::testing::read_kitti_loop_pairs(shared);
  const auto& pairs = prepared_pairs(shared);
  const scancontext::ScanContextConfig sc;
  LoopPolicy policy;
  policy.exclude_recent_s = 0;
  policy.threshold = 0.4;
  policy.verification = fast_gicp();
  policy.verification.asynchronous = false;
  for (std::size_t k = 0; k < raw.size(); ++k) {
    PlaceRecognizer recognizer(std::make_unique<ScanContextScanDescriber>(sc), policy);
    recognizer.add(raw[(k + 5) % raw.size()].candidate, std::nullopt, 0.0, 1);
    recognizer.add(raw[k].candidate, std::nullopt, 1.0, 2);
    recognizer.add(raw[(k + 9) % raw.size()].query, std::nullopt, 2.0, 3);
    const auto decision = recognizer.process(raw[k].query, std::nullopt, 3.0, 4);
    ASSERT_TRUE(decision.candidate) << pairs[k].name;
    EXPECT_EQ(decision.candidate->frame_id, 2) << pairs[k].name;
    // Its distance and yaw are Scan Context's own, computed here from the two scans.
    const auto alignment =
        scancontext::distance(scancontext::make_scan_context(raw[k].query, sc),
                              scancontext::make_scan_context(raw[k].candidate, sc), sc);
    EXPECT_NEAR(decision.candidate->descriptor_distance, alignment.distance, 1e-6);
    ASSERT_TRUE(decision.candidate->yaw_deg);
    EXPECT_DOUBLE_EQ(*decision.candidate->yaw_deg, scancontext::relative_yaw_deg(alignment, sc));
    EXPECT_TRUE(decision.accepted) << pairs[k].name << ": " << decision.reason;
    ASSERT_TRUE(decision.verification);
    const auto error = planar_error(decision.verification->T_candidate_query, pairs[k].reference);
    EXPECT_LT(error.translation_m, 0.1) << pairs[k].name;
    EXPECT_LT(error.yaw_deg, 0.35) << pairs[k].name;
  }
}

TEST(ScanContextRecognizer, ItsMapKeepsTheMatricesAcrossSaveAndLoad) {
  LIDARPR_REQUIRE_SHARED(shared);
  const auto raw = lidarpr::testing::read_kitti_loop_pairs(shared);
  LoopPolicy policy;
  policy.exclude_recent_s = 5;  // the queries processed below are no candidates of the next
  policy.threshold = 0.4;
  const scancontext::ScanContextConfig sc;
  PlaceRecognizer recognizer(std::make_unique<ScanContextScanDescriber>(sc), policy);
  for (std::size_t k = 0; k < 6; ++k) recognizer.add(raw[k].candidate, std::nullopt, 1.0 * k);
  lidarpr::testing::TempDir dir;
  recognizer.save(dir / "map");
  PlaceRecognizer loaded(std::make_unique<ScanContextScanDescriber>(sc), policy);
  loaded.load(dir / "map");
  for (std::size_t k = 0; k < 3; ++k) {
    const auto a = recognizer.process(raw[k].query, std::nullopt, 100.0 + k);
    const auto b = loaded.process(raw[k].query, std::nullopt, 100.0 + k);
    ASSERT_TRUE(a.candidate && b.candidate);
    EXPECT_LT(a.candidate->id, 6);
    EXPECT_EQ(b.candidate->id, a.candidate->id);
    EXPECT_EQ(b.candidate->descriptor_distance, a.candidate->descriptor_distance);
    EXPECT_EQ(b.candidate->yaw_deg, a.candidate->yaw_deg);
  }
  // A descriptor alone cannot join: its place would have no matrix to re-rank by.
  EXPECT_THAT([&] { recognizer.add(std::vector<float>(20, 1.0f), std::nullopt, 20.0); },
              ThrowsError(HasSubstr("add the scan")));
  // Another Scan Context (more sectors) is another describer; a map without matrices (a
  // model's) is not this one's.
  scancontext::ScanContextConfig other = sc;
  other.sectors = 72;
  PlaceRecognizer wider(std::make_unique<ScanContextScanDescriber>(other), policy);
  EXPECT_THAT([&] { wider.load(dir / "map"); }, ThrowsError(HasSubstr("scan_context-20x60")));
  // The same describer's map stripped of its matrices cannot be re-ranked: refused, named.
  auto meta = nlohmann::json::parse(lidarpr::testing::read_text(dir / "map" / "meta.json"));
  meta.erase("reranker");
  atomic_write_file(dir / "map" / "meta.json", meta.dump());
  std::filesystem::remove(dir / "map" / "rerank.npy");
  EXPECT_THAT([&] { loaded.load(dir / "map"); },
              ThrowsError(HasSubstr("keeps every place's scan_context row (1200 floats, "
                                    "rerank.npy), and this one has none")));
  EXPECT_EQ(loaded.size(), 9u);  // the map it had stays
}

TEST(FastGicp, AgreesWithPclGicpOnTheRealLoopPairs) {
  LIDARPR_REQUIRE_SHARED(shared);
  if (!build::kWithPcl) LIDARPR_SKIP() << "built without PCL";
  VerificationConfig pcl = fast_gicp();
  pcl.method = VerificationMethod::kGicp;
  for (const auto& pair : prepared_pairs(shared)) {
    const auto ours = verify(pair.query, pair.candidate, pair.from_official_poses, fast_gicp());
    const auto theirs = verify(pair.query, pair.candidate, pair.from_official_poses, pcl);
    const auto [meters, degrees] = pose_error(ours.T_candidate_query, theirs.T_candidate_query);
    EXPECT_LT(meters, 0.1) << pair.name;
    EXPECT_LT(degrees, 0.3) << pair.name;
    EXPECT_NEAR(ours.overlap, theirs.overlap, 0.03) << pair.name;
  }
}

TEST(FastGicp, RejectsThePairsScansSwappedForOtherPlaces) {
  LIDARPR_REQUIRE_SHARED(shared);
  const auto& pairs = prepared_pairs(shared);
  // Pair 0's query (frame 4524, near the start) against pair 11's candidate (frame 558,
  // elsewhere): only the road surface finds partners, not the buildings.
  const auto right = verify(pairs[0].query, pairs[0].candidate, pairs[0].reference, fast_gicp());
  const auto wrong = verify(pairs[0].query, pairs[11].candidate, pairs[0].reference, fast_gicp());
  EXPECT_FALSE(wrong.accepted) << "overlap " << wrong.overlap;
  EXPECT_LT(wrong.overlap, right.overlap - 0.3);
}

TEST(FastGicp, BadSettingsAndCloudsAreNamed) {
  const std::vector<float> xyz = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  EXPECT_THAT([&] { plane_normals(xyz, 2); },
              ThrowsError(HasSubstr("loop.policy.verification.normal_neighbours must be >= 3")));
  const std::vector<float> two_normals = {0, 0, 1, 0, 0, 1};
  EXPECT_THAT([&] { GicpTarget(xyz, two_normals); },
              ThrowsError(HasSubstr("12 coordinates and 6 normal components")));
  const std::vector<float> none;
  const GicpTarget searched_only(xyz, none);
  EXPECT_THAT([&] { searched_only.align(xyz, plane_normals(xyz, 3), {}, GicpSettings{}); },
              ThrowsError(HasSubstr("a target without normals cannot be aligned onto")));
  float squared = 0;
  const float far[3] = {100, 0, 0};
  EXPECT_EQ(searched_only.nearest(far, 4.0f, &squared), -1);
  EXPECT_EQ(squared, std::numeric_limits<float>::infinity());
  const float near[3] = {1.1f, 0.9f, 0};
  EXPECT_EQ(searched_only.nearest(near, 4.0f, &squared), 3);
  EXPECT_NEAR(squared, 0.02f, 1e-6);
  VerificationConfig config = fast_gicp();
  const VerificationCloud empty;
  VerificationCloud cloud;
  cloud.xyz = xyz;
  EXPECT_THAT([&] { verify(empty, cloud, Eigen::Isometry3d::Identity(), config); },
              ThrowsError(HasSubstr("two clouds with points (got 0 and 4)")));
  LoopPolicy policy;
  policy.verification = config;
  policy.verification.normal_neighbours = 2;
  EXPECT_THAT([&] { check_policy(policy); },
              ThrowsError(HasSubstr("loop.policy.verification.normal_neighbours: got 2")));
  policy.verification = config;
  policy.verification.coarse_voxels_m = {1.0, 2.0};
  EXPECT_THAT([&] { check_policy(policy); },
              ThrowsError(HasSubstr("loop.policy.verification.coarse_voxels_m[1]: got 2")));
}

TEST(VerificationCloud, IsTheCentroidOfEachOccupiedVoxel) {
  data::Scan scan;
  Rng rng(5);
  for (int i = 0; i < 3000; ++i) {
    scan.points.push_back({static_cast<float>(rng.uniform(-20, 20)),
                           static_cast<float>(rng.uniform(-20, 20)),
                           static_cast<float>(rng.uniform(-2, 3)), 0.0f});
  }
  scan.points.push_back({NAN, 0, 0, 0});
  const double voxel = 0.5;
  // The direct computation: a std::map from voxel coordinates to sums.
  std::map<std::tuple<long, long, long>, std::array<double, 4>> sums;
  for (const auto& p : scan.points) {
    if (!std::isfinite(p.x)) continue;
    auto& s = sums[{static_cast<long>(std::floor(p.x / voxel)),
                    static_cast<long>(std::floor(p.y / voxel)),
                    static_cast<long>(std::floor(p.z / voxel))}];
    s[0] += p.x;
    s[1] += p.y;
    s[2] += p.z;
    s[3] += 1;
  }
  const auto cloud = verification_cloud(scan, voxel);
  ASSERT_EQ(cloud.size(), sums.size());
  std::size_t i = 0;
  for (const auto& [key, s] : sums) {  // std::map's order is the key order, as the cloud's
    for (int d = 0; d < 3; ++d) {
      EXPECT_NEAR(cloud.xyz[3 * i + static_cast<std::size_t>(d)],
                  s[static_cast<std::size_t>(d)] / s[3], 1e-5);
    }
    ++i;
  }
  EXPECT_EQ(verification_cloud(scan, 0.0).size(), 3000u);
}

TEST(PlaneNormals, AreThoseOfTheSurfaceThePointsLieOn) {
  // A tilted plane z = 0.3 x - 0.2 y, sampled on a grid, and a sphere of radius 10.
  std::vector<float> plane, sphere;
  for (int u = -20; u <= 20; ++u) {
    for (int v = -20; v <= 20; ++v) {
      const double x = 0.25 * u, y = 0.25 * v;
      plane.insert(plane.end(), {static_cast<float>(x), static_cast<float>(y),
                                 static_cast<float>(0.3 * x - 0.2 * y)});
      const double theta = 0.05 * (u + 21), phi = 0.15 * (v + 21);
      sphere.insert(sphere.end(), {static_cast<float>(10 * std::sin(theta) * std::cos(phi)),
                                   static_cast<float>(10 * std::sin(theta) * std::sin(phi)),
                                   static_cast<float>(10 * std::cos(theta))});
    }
  }
  const Eigen::Vector3d expected = Eigen::Vector3d(-0.3, 0.2, 1.0).normalized();
  const auto normals = plane_normals(plane, 20);
  for (std::size_t i = 0; i < plane.size() / 3; ++i) {
    const Eigen::Vector3d n(normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]);
    EXPECT_NEAR(std::abs(n.dot(expected)), 1.0, 1e-5) << i;
  }
  const auto radial = plane_normals(sphere, 10);
  for (std::size_t i = 0; i < sphere.size() / 3; ++i) {
    const Eigen::Vector3d p(sphere[3 * i], sphere[3 * i + 1], sphere[3 * i + 2]);
    const Eigen::Vector3d n(radial[3 * i], radial[3 * i + 1], radial[3 * i + 2]);
    EXPECT_GT(std::abs(n.dot(p.normalized())), 0.99) << i;
  }
}

}  // namespace
}  // namespace lidarpr::recognition
