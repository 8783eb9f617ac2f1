#include "sim/simulator.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <unordered_set>

#include "core/atomic_file.h"
#include "core/error.h"
#include "support/test_support.h"

namespace lidarpr::sim {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

SimulationConfig small_config(const fs::path& root) {
  SimulationConfig c;
  c.root = root.string();
  c.sensor = "vlp16";
  c.threads = 2;
  c.trajectory.length = 240;
  c.trajectory.laps = 2;
  c.trajectory.frame_distance = 12;
  c.sessions = {SessionConfig{}, SessionConfig{"01", true, 3.5, 0.5, true, true, true, 2.0}};
  return c;
}

std::map<std::string, std::string> folder_contents(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.is_regular_file())
      files[fs::relative(entry.path(), root).string()] = read_file(entry.path());
  }
  return files;
}

TEST(Simulator, SameSeedGivesByteIdenticalOutputWhateverTheThreads) {
  testing::TempDir dir;
  for (auto format : {DatasetFormat::kKitti, DatasetFormat::kHelipr}) {
    auto a = small_config(dir / "a");
    a.trajectory.frame_distance = 30;
    a.format = format;
    a.threads = 1;
    auto b = a;
    b.root = (dir / "b").string();
    b.threads = 2;
    Simulation(a, 42).write();
    Simulation(b, 42).write();
    const auto files_a = folder_contents(a.root), files_b = folder_contents(b.root);
    EXPECT_GT(files_a.size(), 30u);
    EXPECT_TRUE(files_a == files_b) << "format " << int(format);
    auto c = a;
    c.root = (dir / "c").string();
    Simulation(c, 43).write();
    EXPECT_FALSE(folder_contents(c.root) == files_a);
    fs::remove_all(dir / "a"), fs::remove_all(dir / "b"), fs::remove_all(dir / "c");
  }
}

// World-frame points of a scan, keyed by 0.5 m voxel.
std::unordered_set<std::int64_t> voxels(const data::Scan& scan, const Eigen::Isometry3d& T,
                                        double size) {
  std::unordered_set<std::int64_t> out;
  for (const auto& p : scan.points) {
    const Eigen::Vector3d w = T * Eigen::Vector3d(p.x, p.y, p.z);
    const auto x = static_cast<std::int64_t>(std::floor(w.x() / size)),
               y = static_cast<std::int64_t>(std::floor(w.y() / size)),
               z = static_cast<std::int64_t>(std::floor(w.z() / size));
    out.insert((x * 73856093) ^ (y * 19349663) ^ (z * 83492791));
  }
  return out;
}

double overlap(const data::Scan& a, const Eigen::Isometry3d& Ta, const data::Scan& b,
               const Eigen::Isometry3d& Tb) {
  const auto va = voxels(a, Ta, 0.5), vb = voxels(b, Tb, 0.5);
  std::size_t common = 0;
  for (auto v : va) common += vb.count(v);
  return static_cast<double>(common) / static_cast<double>(std::min(va.size(), vb.size()));
}

TEST(Simulator, RevisitsSeeTheSameStructures) {
  testing::TempDir dir;
  auto config = small_config(dir.path());
  config.sessions = {SessionConfig{}, SessionConfig{"01", true, 0.0, 0.0, true, true, true, 0.0}};
  const Simulation sim(config, 7);
  const auto& frames = sim.sessions()[0].frames;
  const double lap = sim.trajectory().road.length();
  // Frame i in lap 1 and the frame nearest to it in lap 2 (same place, other pass).
  const std::size_t i = 3;
  std::size_t j = 0;
  double best = 1e9;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (frames[k].s < lap) continue;
    const double d =
        (frames[k].T_world_sensor.translation() - frames[i].T_world_sensor.translation()).norm();
    if (d < best) best = d, j = k;
  }
  ASSERT_LT(best, 8.0);
  const auto a = sim.scan(0, i), b = sim.scan(0, j);
  const double revisit = overlap(a, frames[i].T_world_sensor, b, frames[j].T_world_sensor);
  // Not all: foliage returns differ from pass to pass (beams go a varying depth into leaves)
  // and the body's roll and pitch differ, moving every beam's footprint on the walls.
  EXPECT_GT(revisit, 0.4) << "distance " << best;
  // The farthest place shares far less (the scans still reach each other's edges).
  std::size_t far = 0;
  double farthest = 0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const double d =
        (frames[k].T_world_sensor.translation() - frames[i].T_world_sensor.translation()).norm();
    if (d > farthest) farthest = d, far = k;
  }
  const auto c = sim.scan(0, far);
  EXPECT_LT(overlap(a, frames[i].T_world_sensor, c, frames[far].T_world_sensor), 0.3 * revisit)
      << farthest;
  // Reverse session: the frame nearest to frame i faces the other way and still overlaps.
  const auto& reverse = sim.sessions()[1].frames;
  std::size_t r = 0;
  best = 1e9;
  for (std::size_t k = 0; k < reverse.size(); ++k) {
    const double d =
        (reverse[k].T_world_sensor.translation() - frames[i].T_world_sensor.translation()).norm();
    if (d < best) best = d, r = k;
  }
  const Eigen::Vector3d fa = frames[i].T_world_sensor.linear().col(0),
                        fr = reverse[r].T_world_sensor.linear().col(0);
  EXPECT_LT(fa.dot(fr), -0.9);
  EXPECT_GT(overlap(a, frames[i].T_world_sensor, sim.scan(1, r), reverse[r].T_world_sensor), 0.3);
}

struct ChangeCase {
  const char* name;
  bool parked, vegetation, construction;
  std::set<Category> allowed;
};

class SessionChanges : public ::testing::TestWithParam<ChangeCase> {};

// The primitives of a session that are not in the base world, and those of the base
// world the session lacks (a scatter volume of another density counts as changed).
std::vector<Primitive> difference(const std::vector<Primitive>& a,
                                  const std::vector<Primitive>& b) {
  std::vector<Primitive> out;
  for (const auto& p : a) {
    bool found = false;
    for (const auto& q : b) {
      if (q.object == p.object && q.center == p.center && q.half == p.half && q.shape == p.shape &&
          q.fill == p.fill) {
        found = true;
        break;
      }
    }
    if (!found) out.push_back(p);
  }
  return out;
}

TEST_P(SessionChanges, DifferOnlyWhereConfigured) {
  const auto& c = GetParam();
  testing::TempDir dir;
  auto config = small_config(dir.path());
  config.trajectory.laps = 1;
  config.sessions = {SessionConfig{}, SessionConfig{"01", false, 0.0, 1.0, c.parked, c.vegetation,
                                                    c.construction, 0.0}};
  const Simulation sim(config, 9);
  const auto& base = sim.sessions()[0].world.primitives();
  const auto& changed = sim.sessions()[1].world.primitives();
  auto removed = difference(base, changed), added = difference(changed, base);
  EXPECT_GE(removed.size() + added.size(), 3u) << c.name;
  for (const auto* set : {&removed, &added}) {
    for (const auto& p : *set)
      EXPECT_TRUE(c.allowed.count(p.category)) << c.name << ": category " << int(p.category);
  }
  // Ray by ray: where the two sessions' returns differ, the ray passes through a changed object.
  std::vector<Primitive> changed_objects = removed;
  changed_objects.insert(changed_objects.end(), added.begin(), added.end());
  const auto& frames = sim.sessions()[0].frames;
  const LidarSimulator lidar(sim.sensor(), config.noise);
  std::size_t differing = 0;
  for (std::size_t f = 0; f < frames.size(); f += 4) {
    const auto& T = frames[f].T_world_sensor;
    for (int laser = 0; laser < sim.sensor().rings(); ++laser) {
      for (int step = 0; step < sim.sensor().azimuth_samples; step += 3) {
        const Ray ray{T.translation(), T.linear() * lidar.direction(laser, step)};
        const auto h0 = sim.sessions()[0].world.cast(ray, 100),
                   h1 = sim.sessions()[1].world.cast(ray, 100);
        const bool same =
            h0.has_value() == h1.has_value() && (!h0 || std::abs(h0->t - h1->t) < 1e-9);
        if (same) continue;
        ++differing;
        const double reach = std::max(h0 ? h0->t : 100.0, h1 ? h1->t : 100.0) + 1e-6;
        bool explained = false;
        for (const auto& p : changed_objects)
          explained = explained || intersect(p, ray, 0, reach).has_value();
        ASSERT_TRUE(explained) << c.name << ": frame " << f << " laser " << laser << " step "
                               << step;
      }
    }
  }
  EXPECT_GT(differing, 10u) << c.name;
}

INSTANTIATE_TEST_SUITE_P(
    Kinds, SessionChanges,
    ::testing::Values(ChangeCase{"parked", true, false, false, {Category::kParked}},
                      ChangeCase{
                          "vegetation", false, true, false, {Category::kCrown, Category::kFoliage}},
                      ChangeCase{"construction", false, false, true, {Category::kBuilding}}),
    [](const auto& test_case) { return std::string(test_case.param.name); });

TEST(Simulator, NoChangeMeansTheSameWorld) {
  testing::TempDir dir;
  auto config = small_config(dir.path());
  config.sessions = {SessionConfig{}, SessionConfig{"01", false, 0.0, 0.0, true, true, true, 0.0}};
  const Simulation sim(config, 9);
  EXPECT_EQ(sim.sessions()[0].world.primitives().size(),
            sim.sessions()[1].world.primitives().size());
  EXPECT_TRUE(difference(sim.sessions()[0].world.primitives(), sim.sessions()[1].world.primitives())
                  .empty());
  EXPECT_TRUE(sim.sessions()[1].agents.empty());
}

TEST(Simulator, DynamicObjectsAppearInScans) {
  testing::TempDir dir;
  auto config = small_config(dir.path());
  config.sessions = {SessionConfig{"00", false, 0.0, 0.0, true, true, true, 20.0}};
  const Simulation sim(config, 9);
  EXPECT_EQ(sim.sessions()[0].agents.size(), 48u);  // 20 per 100 m of a 240 m road
  std::size_t dynamic_points = 0;
  for (std::size_t f = 0; f < 5; ++f) {
    std::vector<std::int32_t> ids;
    sim.scan(0, f, &ids);
    for (auto id : ids) dynamic_points += id <= -2;
  }
  EXPECT_GT(dynamic_points, 100u);
}

TEST(Simulator, RejectsBadConfigs) {
  testing::TempDir dir;
  auto config = small_config(dir.path());
  config.sensor = "hdl65";
  try {
    Simulation sim(config, 1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("simulation.sensor"));
    EXPECT_THAT(e.what(), HasSubstr("hdl65"));
  }
  config = small_config(dir.path());
  config.sessions[1].name = "00";
  try {
    Simulation sim(config, 1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("session name '00' appears twice"));
  }
  config = small_config(dir.path());
  config.trajectory.source = TrajectorySource::kFile;
  config.trajectory.poses_file = (dir / "missing.txt").string();
  try {
    Simulation sim(config, 1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("missing.txt"));
  }
  dir.write("bad.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0\n");
  config.trajectory.poses_file = (dir / "bad.txt").string();
  try {
    Simulation sim(config, 1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("line 2: expected 12 numbers"));
  }
  config = small_config(dir.path());
  config.sessions[0].name = "a/b";
  try {
    Simulation(config, 1).write();
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("a/b"));
  }
}

TEST(Trajectory, RealKittiTrajectoryBecomesLidarPoses) {
  LIDARPR_REQUIRE_SHARED(shared);
  const auto poses =
      read_kitti_camera_poses((shared / "data/trajectories/kitti_00_poses.txt").string());
  ASSERT_EQ(poses.size(), 4541u);
  // T_w_velo = Tr^-1 P Tr: the LiDAR moves in its own x-y plane (z up), about 3.7 km in total.
  double length = 0;
  for (std::size_t i = 1; i < poses.size(); ++i)
    length += (poses[i].translation() - poses[i - 1].translation()).norm();
  EXPECT_NEAR(length, 3724, 50);
  EXPECT_GT(poses[100].linear()(2, 2), 0.99);
  testing::TempDir dir;
  auto config = small_config(dir.path());
  config.trajectory.source = TrajectorySource::kFile;
  config.trajectory.poses_file = (shared / "data/trajectories/kitti_00_poses.txt").string();
  config.trajectory.times_file = (shared / "data/trajectories/kitti_00_times.txt").string();
  config.trajectory.frame_distance = 5;
  config.trajectory.max_frames = 30;
  config.sessions.resize(1);
  const Simulation sim(config, 3);
  ASSERT_EQ(sim.sessions()[0].frames.size(), 30u);
  EXPECT_NEAR(sim.trajectory().road.length(), length, 5);
  EXPECT_GT(sim.scan(0, 10).size(), 10000u);
}

}  // namespace
}  // namespace lidarpr::sim
