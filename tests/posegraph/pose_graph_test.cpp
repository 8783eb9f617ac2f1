// The pose graph against references computed apart from it: a linear least-squares problem
// solved with Eigen (translations only, rotations held by their information), drives with
// drifting odometry whose truth is known, false closures with and without the robust loss,
// and bad input.
#include "posegraph/pose_graph.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <vector>

#include "core/error.h"
#include "core/npy.h"
#include "core/rng.h"
#include "support/error_matchers.h"
#include "support/test_support.h"

namespace lidarpr::posegraph {
namespace {

using lidarpr::testing::message_of;
using ::testing::HasSubstr;

Eigen::Isometry3d planar_pose(double x, double y, double yaw_rad) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, 0);
  return T;
}

/// Information of independent errors: sigma_t [m] on each axis, sigma_r [rad] on each angle.
Matrix6d diagonal_information(double sigma_t, double sigma_r) {
  Matrix6d information = Matrix6d::Zero();
  information.diagonal() << Eigen::Vector3d::Constant(1 / (sigma_t * sigma_t)),
      Eigen::Vector3d::Constant(1 / (sigma_r * sigma_r));
  return information;
}

double position_rmse(const std::vector<Eigen::Isometry3d>& estimate,
                     const std::vector<Eigen::Isometry3d>& truth) {
  double sum = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    sum += (estimate[i].translation() - truth[i].translation()).squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(truth.size()));
}

// With every rotation the identity and held there (a rotation information 1e10 times the
// translation's), the problem is linear in the positions: sum over edges of
// (p_b - p_a - t_ab)^T L (p_b - p_a - t_ab), p_0 fixed. Its normal equations, solved by
// Eigen, are the reference.
TEST(PoseGraph, MatchesTheLinearLeastSquaresSolution) {
  Rng rng(3);
  const int nodes = 12;
  PoseGraphConfig squared;  // the loop edges squared too: one least-squares problem
  squared.loop_loss = LoopLoss::kNone;
  PoseGraph linear(squared);
  std::vector<Eigen::Vector3d> initial;
  for (int i = 0; i < nodes; ++i) {
    initial.emplace_back(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-1, 1));
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = initial.back();
    linear.add_node(T);
  }
  struct LinearEdge {
    int a, b;
    Eigen::Vector3d t;
    Eigen::Matrix3d information;
  };
  std::vector<LinearEdge> edges;
  for (int i = 0; i + 1 < nodes; ++i) edges.push_back({i, i + 1, {}, {}});
  edges.push_back({0, 7, {}, {}});
  edges.push_back({3, 11, {}, {}});
  edges.push_back({9, 2, {}, {}});
  for (auto& e : edges) {
    e.t = Eigen::Vector3d(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-1, 1));
    Eigen::Matrix3d m = Eigen::Matrix3d::Random();
    e.information = m * m.transpose() + Eigen::Matrix3d::Identity();  // symmetric, > 0
    Matrix6d information = Matrix6d::Zero();
    information.topLeftCorner<3, 3>() = e.information;
    information.bottomRightCorner<3, 3>() = 1e10 * Eigen::Matrix3d::Identity();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = e.t;
    const bool loop = e.b != e.a + 1;
    loop ? linear.add_loop_edge(e.a, e.b, T, information)
         : linear.add_odometry_edge(e.a, e.b, T, information);
  }
  const OptimizationReport report = linear.optimize();
  EXPECT_TRUE(report.converged);
  EXPECT_LT(report.final_cost, report.initial_cost);

  // Normal equations over p_1 .. p_{n-1}.
  const int unknowns = 3 * (nodes - 1);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(unknowns, unknowns);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(unknowns);
  for (const auto& e : edges) {
    // r = p_b - p_a - t; with p_0 known its terms move to the right-hand side.
    Eigen::Vector3d known = -e.t;
    if (e.a == 0) known -= initial[0];
    if (e.b == 0) known += initial[0];
    const auto block = [](int node) { return 3 * (node - 1); };
    const std::vector<std::pair<int, double>> terms = {{e.b, 1.0}, {e.a, -1.0}};
    for (const auto& [u, su] : terms) {
      if (u == 0) continue;
      g.segment<3>(block(u)) -= su * e.information * known;
      for (const auto& [v, sv] : terms) {
        if (v == 0) continue;
        H.block<3, 3>(block(u), block(v)) += su * sv * e.information;
      }
    }
  }
  const Eigen::VectorXd solution = H.ldlt().solve(g);
  EXPECT_NEAR((linear.pose(0).translation() - initial[0]).norm(), 0, 1e-12);  // the gauge
  for (int i = 1; i < nodes; ++i) {
    const Eigen::Vector3d expected = solution.segment<3>(3 * (i - 1));
    EXPECT_NEAR((linear.pose(i).translation() - expected).norm(), 0, 1e-5) << "node " << i;
    EXPECT_NEAR(Eigen::AngleAxisd(linear.pose(i).rotation()).angle(), 0, 1e-6) << "node " << i;
  }
}

/// The odometry edges' information: 5 cm and 0.2 deg a step, loose enough to cover the drift
/// below (a bias of 0.02 deg a metre is not the random walk an information matrix models;
/// edges much tighter than the bias make the closures disagree with them by many standard
/// deviations, which the robust loss then discounts).
const Matrix6d kOdometryInformation = diagonal_information(0.05, 0.2 * M_PI / 180);

/// Two laps of a circle of radius 30 m (one node a metre), odometry erring by 1 % of each
/// step's length (at random: a uniform scale error would close the circle as well as the
/// truth, which no closure can see) and drifting by 0.02 deg/m of yaw, and loop edges from
/// the truth (with noise) every 10th node of the second lap to the node a lap before.
struct Drive {
  std::vector<Eigen::Isometry3d> truth, odometry;
  std::vector<std::pair<int, int>> loops;
};

Drive circle_drive(std::uint64_t seed) {
  Drive drive;
  const int per_lap = 188;  // 2 pi 30 m, one metre apart
  const double radius = 30.0;
  for (int i = 0; i < 2 * per_lap; ++i) {
    const double angle = 2 * M_PI * i / per_lap;
    drive.truth.push_back(
        planar_pose(radius * std::sin(angle), radius * (1 - std::cos(angle)), angle));
  }
  Rng rng(seed);
  drive.odometry.push_back(drive.truth[0]);
  for (std::size_t i = 1; i < drive.truth.size(); ++i) {
    const Eigen::Isometry3d step = drive.truth[i - 1].inverse() * drive.truth[i];
    Eigen::Isometry3d measured = step;
    measured.translation() *= 1 + 0.01 * rng.normal();
    const double yaw_error = (0.02 + 0.005 * rng.normal()) * M_PI / 180 * step.translation().norm();
    measured.linear() =
        Eigen::AngleAxisd(yaw_error, Eigen::Vector3d::UnitZ()).toRotationMatrix() * step.linear();
    drive.odometry.push_back(drive.odometry.back() * measured);
  }
  for (int i = per_lap; i < 2 * per_lap; i += 10) drive.loops.emplace_back(i - per_lap, i);
  return drive;
}

PoseGraph graph_of(const Drive& drive, PoseGraphConfig config, std::uint64_t seed) {
  PoseGraph graph(config);
  for (const auto& T : drive.odometry) graph.add_node(T);
  for (std::size_t i = 1; i < drive.odometry.size(); ++i) {
    graph.add_odometry_edge(static_cast<std::int64_t>(i - 1), static_cast<std::int64_t>(i),
                            drive.odometry[i - 1].inverse() * drive.odometry[i],
                            kOdometryInformation);
  }
  Rng rng(seed);
  const Matrix6d loop_information = diagonal_information(0.1, 0.5 * M_PI / 180);
  for (const auto& [a, b] : drive.loops) {
    Eigen::Isometry3d measured = drive.truth[static_cast<std::size_t>(a)].inverse() *
                                 drive.truth[static_cast<std::size_t>(b)];
    measured.translation() += 0.05 * Eigen::Vector3d(rng.normal(), rng.normal(), 0);
    measured.linear() = Eigen::AngleAxisd(0.2 * M_PI / 180 * rng.normal(), Eigen::Vector3d::UnitZ())
                            .toRotationMatrix() *
                        measured.linear();
    graph.add_loop_edge(a, b, measured, loop_information);
  }
  return graph;
}

TEST(PoseGraph, LoopEdgesCorrectADriftingTrajectory) {
  const Drive drive = circle_drive(5);
  PoseGraph graph = graph_of(drive, {}, 7);
  const double before = position_rmse(graph.poses(), drive.truth);
  const OptimizationReport report = graph.optimize();
  const double after = position_rmse(graph.poses(), drive.truth);
  std::printf(
      "[ drive ] %zu nodes, %zu loop edges: ATE %.3f m -> %.3f m in %d iterations, %.1f ms\n",
      graph.size(), drive.loops.size(), before, after, report.iterations, 1e3 * report.time_s);
  EXPECT_GT(before, 2.0);  // the drift is real
  EXPECT_LT(after, before / 10);
  EXPECT_LT(after, 0.15);
  EXPECT_TRUE(report.converged);
  for (const double e : graph.loop_edge_errors()) EXPECT_LT(e, 5.0);  // consistent closures
  // Optimising again from the optimum changes nothing.
  const auto optimum = graph.poses();
  graph.optimize();
  EXPECT_LT(position_rmse(graph.poses(), optimum), 1e-6);
}

TEST(PoseGraph, IncrementalOptimisationReachesTheBatchOptimum) {
  const Drive drive = circle_drive(11);
  PoseGraph batch = graph_of(drive, {}, 13);
  batch.optimize();
  // The same graph grown as a robot grows it: nodes and edges as they come, an optimisation
  // after each closure.
  PoseGraph online;
  std::size_t next_loop = 0;
  for (std::size_t i = 0; i < drive.odometry.size(); ++i) {
    // A new node enters at its odometry pose chained onto the corrected previous one.
    online.add_node(i == 0 ? drive.odometry[0]
                           : online.pose(static_cast<std::int64_t>(i - 1)) *
                                 (drive.odometry[i - 1].inverse() * drive.odometry[i]));
    if (i > 0) {
      online.add_odometry_edge(static_cast<std::int64_t>(i - 1), static_cast<std::int64_t>(i),
                               drive.odometry[i - 1].inverse() * drive.odometry[i],
                               kOdometryInformation);
    }
    while (next_loop < batch.edges().size()) {
      const Edge& e = batch.edges()[next_loop];
      if (!e.loop) {
        ++next_loop;
        continue;
      }
      if (static_cast<std::size_t>(e.to) != i) break;
      online.add_loop_edge(e.from, e.to, e.T_from_to, e.information);
      online.optimize();
      ++next_loop;
    }
  }
  online.optimize();
  EXPECT_LT(position_rmse(online.poses(), batch.poses()), 5e-3);
}

TEST(PoseGraph, TheRobustLossSurvivesFalseClosures) {
  Drive drive = circle_drive(17);
  const double clean = [&] {
    PoseGraph graph = graph_of(drive, {}, 19);
    graph.optimize();
    return position_rmse(graph.poses(), drive.truth);
  }();
  // Three closures between places 40-60 m apart, claimed to be the same place (identity).
  const std::vector<std::pair<int, int>> wrong = {{30, 300}, {60, 330}, {90, 350}};
  const auto with_false = [&](PoseGraphConfig config) {
    PoseGraph graph = graph_of(drive, config, 19);
    for (const auto& [a, b] : wrong) {
      graph.add_loop_edge(a, b, Eigen::Isometry3d::Identity(),
                          diagonal_information(0.1, 0.5 * M_PI / 180));
    }
    graph.optimize();
    return graph;
  };
  PoseGraphConfig squared;
  squared.loop_loss = LoopLoss::kNone;
  const PoseGraph cauchy = with_false({});
  const PoseGraph plain = with_false(squared);
  const double robust_ate = position_rmse(cauchy.poses(), drive.truth);
  const double plain_ate = position_rmse(plain.poses(), drive.truth);
  std::printf(
      "[ false closures ] ATE clean %.3f m, with 3 false closures: Cauchy %.3f m, "
      "squared %.3f m\n",
      clean, robust_ate, plain_ate);
  EXPECT_LT(robust_ate, clean + 0.1);
  EXPECT_GT(plain_ate, 10 * robust_ate);
  // The false edges stand out by their whitened error; the true ones do not.
  const auto errors = cauchy.loop_edge_errors();
  ASSERT_EQ(errors.size(), drive.loops.size() + wrong.size());
  for (std::size_t i = 0; i < drive.loops.size(); ++i) EXPECT_LT(errors[i], 5.0) << "edge " << i;
  for (std::size_t i = drive.loops.size(); i < errors.size(); ++i) EXPECT_GT(errors[i], 50.0);
}

TEST(PoseGraph, SavedAndLoadedItOptimisesToTheSameTrajectory) {
  const Drive drive = circle_drive(5);
  PoseGraph graph = graph_of(drive, {}, 7);
  lidarpr::testing::TempDir dir;
  graph.save(dir / "graph");
  PoseGraph loaded = PoseGraph::load(dir / "graph");
  ASSERT_EQ(loaded.size(), graph.size());
  ASSERT_EQ(loaded.edges().size(), graph.edges().size());
  for (std::size_t k = 0; k < graph.edges().size(); ++k) {
    const Edge &a = graph.edges()[k], &b = loaded.edges()[k];
    EXPECT_EQ(a.from, b.from);
    EXPECT_EQ(a.to, b.to);
    EXPECT_EQ(a.loop, b.loop);
    EXPECT_LT((a.T_from_to.matrix() - b.T_from_to.matrix()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ(a.information, b.information);
  }
  graph.optimize();
  loaded.optimize();
  EXPECT_LT(position_rmse(loaded.poses(), graph.poses()), 1e-9);
  // Saved after optimising, the estimates are the optimum's.
  graph.save(dir / "optimised");
  EXPECT_LT(position_rmse(PoseGraph::load(dir / "optimised").poses(), graph.poses()), 1e-12);
}

TEST(PoseGraph, FixedNodesKeepTheirPosesAndTransformedNodesMoveRigidly) {
  // Three nodes along x, node 2 fixed at 20 m, while the odometry measures two steps of
  // 11 m: node 2 stays where it was put and the free node 1 settles halfway between what
  // its two edges say (11 m from node 0, 9 m before node 2): 10 m.
  PoseGraph graph;
  graph.add_node(planar_pose(0, 0, 0));
  graph.add_node(planar_pose(11, 0, 0));
  graph.add_node(planar_pose(20, 0, 0), /*fixed=*/true);
  EXPECT_TRUE(graph.fixed(0));  // the gauge, always
  EXPECT_FALSE(graph.fixed(1));
  EXPECT_TRUE(graph.fixed(2));
  const Matrix6d information = diagonal_information(0.1, 0.01);
  graph.add_odometry_edge(0, 1, planar_pose(11, 0, 0), information);
  graph.add_odometry_edge(1, 2, planar_pose(11, 0, 0), information);
  graph.optimize();
  EXPECT_NEAR(graph.pose(2).translation().x(), 20.0, 1e-12);
  EXPECT_NEAR(graph.pose(1).translation().x(), 10.0, 1e-3);  // the solver's tolerance
  graph.set_fixed(0, false);                                 // refused for the gauge: still fixed
  EXPECT_TRUE(graph.fixed(0));
  // A rigid move of nodes 1 and 2 (a session located in a prior map's frame).
  const Eigen::Isometry3d T = planar_pose(5, 2, M_PI / 2);
  graph.transform_nodes(1, T);
  EXPECT_LT((graph.pose(2).matrix() - (T * planar_pose(20, 0, 0)).matrix()).cwiseAbs().maxCoeff(),
            1e-9);
  EXPECT_NEAR(graph.pose(0).translation().norm(), 0.0, 1e-12);
  EXPECT_THAT(message_of([&] { graph.transform_nodes(3, T); }), HasSubstr("node 3 does not exist"));
  // Saved and loaded, the fixed flags come back.
  lidarpr::testing::TempDir dir;
  graph.save(dir / "graph");
  const PoseGraph loaded = PoseGraph::load(dir / "graph");
  EXPECT_TRUE(loaded.fixed(2));
  EXPECT_FALSE(loaded.fixed(1));
  write_npy(dir / "graph" / "fixed.npy", std::vector<std::uint8_t>{1, 0, 2}, {3});
  EXPECT_THAT(message_of([&] { PoseGraph::load(dir / "graph"); }),
              HasSubstr("fixed.npy: node 2 holds 2, expected 0 or 1"));
  write_npy(dir / "graph" / "fixed.npy", std::vector<std::uint8_t>{1, 0}, {2});
  EXPECT_THAT(message_of([&] { PoseGraph::load(dir / "graph"); }), HasSubstr("expected [3] uint8"));
}

TEST(PoseGraph, ACorruptedSavedGraphIsNamed) {
  PoseGraph graph;
  graph.add_node(planar_pose(0, 0, 0));
  graph.add_node(planar_pose(1, 0, 0.1));
  graph.add_odometry_edge(0, 1, planar_pose(1, 0, 0.1), Matrix6d::Identity());
  lidarpr::testing::TempDir dir;
  graph.save(dir.path());
  const auto edges = read_npy(dir / "edges.npy");
  const auto rewrite_edge = [&](int column, double value) {
    std::vector<double> row(edges.data<double>(), edges.data<double>() + 46);
    row[static_cast<std::size_t>(column)] = value;
    write_npy(dir / "edges.npy", row, {1, 46});
  };
  const auto load_error = [&] {
    try {
      PoseGraph::load(dir.path());
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  rewrite_edge(1, 5.0);
  EXPECT_THAT(load_error(), HasSubstr("edges.npy: edge 0: to 5 is not a node of the graph"));
  rewrite_edge(1, 0.5);
  EXPECT_THAT(load_error(), HasSubstr("to 0.5 is not a node"));
  rewrite_edge(2, 0.5);
  EXPECT_THAT(load_error(), HasSubstr("loop flag 0.5 is neither 0 nor 1"));
  rewrite_edge(9, 2.0);  // qw
  EXPECT_THAT(load_error(), HasSubstr("is not of unit length"));
  rewrite_edge(10, -1.0);  // information(0, 0)
  EXPECT_THAT(load_error(), HasSubstr("the information matrix is not"));
  write_npy(dir / "edges.npy", std::vector<double>(45, 0.0), {1, 45});
  EXPECT_THAT(load_error(), HasSubstr("expected a float64 array of shape [n, 46]"));
  std::vector<double> nodes(14, 0.0);
  nodes[0] = std::nan("");
  nodes[6] = nodes[13] = 1.0;
  write_npy(dir / "nodes.npy", nodes, {2, 7});
  EXPECT_THAT(load_error(), HasSubstr("nodes.npy: node 0"));
  std::filesystem::remove(dir / "nodes.npy");
  EXPECT_THAT(load_error(), HasSubstr("nodes.npy"));
}

TEST(PoseGraph, TheIterationBudgetIsKept) {
  const Drive drive = circle_drive(23);
  PoseGraphConfig one;
  one.max_iterations = 1;
  PoseGraph graph = graph_of(drive, one, 29);
  const OptimizationReport report = graph.optimize();
  EXPECT_LE(report.iterations, 1);
  EXPECT_FALSE(report.converged);
  EXPECT_LE(report.final_cost, report.initial_cost);
}

TEST(PoseGraph, BadInputIsNamedAndLeavesTheGraphAsItWas) {
  PoseGraph graph;
  graph.add_node(Eigen::Isometry3d::Identity());
  graph.add_node(planar_pose(1, 0, 0));
  const Matrix6d information = Matrix6d::Identity();
  Eigen::Isometry3d not_finite = Eigen::Isometry3d::Identity();
  not_finite.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(message_of([&] { graph.add_node(not_finite); }),
              HasSubstr("pose graph: node 2's pose"));
  EXPECT_THAT(message_of([&] { graph.add_odometry_edge(0, 5, planar_pose(1, 0, 0), information); }),
              HasSubstr("odometry edge 0 -> 5 names node 5, but the graph holds nodes 0 to 1"));
  EXPECT_THAT(message_of([&] { graph.add_loop_edge(1, 1, planar_pose(1, 0, 0), information); }),
              HasSubstr("loop edge from node 1 to itself"));
  Eigen::Isometry3d scaled = planar_pose(1, 0, 0);
  scaled.linear() *= 1.1;
  EXPECT_THAT(message_of([&] { graph.add_loop_edge(0, 1, scaled, information); }),
              HasSubstr("loop edge 0 -> 1: the relative pose"));
  Matrix6d asymmetric = information;
  asymmetric(0, 1) = 0.5;
  EXPECT_THAT(message_of([&] { graph.add_loop_edge(0, 1, planar_pose(1, 0, 0), asymmetric); }),
              HasSubstr("the information matrix is not symmetric"));
  Matrix6d singular = information;
  singular(5, 5) = 0;
  EXPECT_THAT(message_of([&] { graph.add_odometry_edge(0, 1, planar_pose(1, 0, 0), singular); }),
              HasSubstr("the information matrix is not positive definite"));
  Matrix6d infinite = information;
  infinite(2, 2) = std::numeric_limits<double>::infinity();
  EXPECT_THAT(message_of([&] { graph.add_odometry_edge(0, 1, planar_pose(1, 0, 0), infinite); }),
              HasSubstr("the information matrix holds a value that is not finite"));
  EXPECT_EQ(graph.size(), 2u);
  EXPECT_TRUE(graph.edges().empty());
  EXPECT_THAT(message_of([&] { graph.pose(2); }), HasSubstr("node 2 does not exist"));
  PoseGraphConfig bad;
  bad.loop_loss_scale = 0;
  EXPECT_THAT(message_of([&] { PoseGraph{bad}; }), HasSubstr("loop_loss_scale must be"));
  PoseGraphConfig no_iterations;
  no_iterations.max_iterations = 0;
  EXPECT_THAT(message_of([&] { PoseGraph{no_iterations}; }),
              HasSubstr("max_iterations must be >= 1, got 0"));
  PoseGraphConfig negative_budget;
  negative_budget.max_time_s = -1;
  EXPECT_THAT(message_of([&] { PoseGraph{negative_budget}; }),
              HasSubstr("max_time_s must be finite and >= 0 (0: no budget), got -1"));
  // Nothing to optimise: no change, no error.
  EXPECT_EQ(graph.optimize().iterations, 0);
  EXPECT_TRUE(graph.pose(1).isApprox(planar_pose(1, 0, 0)));
}

}  // namespace
}  // namespace lidarpr::posegraph
