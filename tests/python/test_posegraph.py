"""lidarpr.PoseGraph and the trajectory errors from Python: a drifting drive corrected by its
closures, a false closure survived by the robust loss and not by squares, ATE and KITTI's
relative error against closed-form values, and bad input named."""

import math

import numpy as np
import pytest

import lidarpr
from conftest import skip_or_fail


def planar(x, y, yaw):
    T = np.eye(4)
    c, s = math.cos(yaw), math.sin(yaw)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = [x, y]
    return T


def information(sigma_t, sigma_r_deg):
    sigma_r = math.radians(sigma_r_deg)
    return np.diag([sigma_t**-2] * 3 + [sigma_r**-2] * 3)


def drive(seed=1):
    """Two laps of a 30 m circle, one node a metre; odometry with 1 % random step error and
    a 0.02 deg/m yaw bias; closures every 10th node of the second lap."""
    rng = np.random.default_rng(seed)
    per_lap, radius = 188, 30.0
    truth = [planar(radius * math.sin(a), radius * (1 - math.cos(a)), a)
             for a in (2 * math.pi * i / per_lap for i in range(2 * per_lap))]
    odometry = [truth[0]]
    for i in range(1, len(truth)):
        step = np.linalg.inv(truth[i - 1]) @ truth[i]
        step[:3, 3] *= 1 + 0.01 * rng.normal()
        step = planar(0, 0, math.radians(0.02 + 0.005 * rng.normal())) @ step
        odometry.append(odometry[-1] @ step)
    loops = [(i - per_lap, i) for i in range(per_lap, 2 * per_lap, 10)]
    return np.array(truth), np.array(odometry), loops


def graph_of(truth, odometry, loops, **settings):
    graph = lidarpr.PoseGraph(**settings)
    for T in odometry:
        graph.add_node(T)
    for i in range(1, len(odometry)):
        graph.add_odometry_edge(i - 1, i, np.linalg.inv(odometry[i - 1]) @ odometry[i],
                                information(0.05, 0.2))
    for a, b in loops:
        graph.add_loop_edge(a, b, np.linalg.inv(truth[a]) @ truth[b], information(0.1, 0.5))
    return graph


@pytest.fixture(autouse=True)
def needs_ceres():
    if not hasattr(lidarpr, "PoseGraph"):
        skip_or_fail("this lidarpr was built without Ceres (LIDARPR_WITH_CERES=OFF)")


def test_closures_correct_the_drift_and_survive_a_false_one():
    truth, odometry, loops = drive()
    graph = graph_of(truth, odometry, loops)
    before = lidarpr.absolute_trajectory_error(graph.poses(), truth, aligned=False)
    report = graph.optimize()
    after = lidarpr.absolute_trajectory_error(graph.poses(), truth, aligned=False)
    assert report["converged"] and report["final_cost"] < report["initial_cost"]
    assert before > 2.0 and after < before / 10
    assert graph.poses().shape == (len(truth), 4, 4) and len(graph) == len(truth)
    np.testing.assert_allclose(graph.pose(0), truth[0], atol=1e-12)  # the gauge

    false = (30, 300)  # places 40 m apart claimed to be one
    robust = graph_of(truth, odometry, loops)
    squared = graph_of(truth, odometry, loops, loop_loss="none")
    for g in (robust, squared):
        g.add_loop_edge(*false, np.eye(4), information(0.1, 0.5))
        g.optimize()
    robust_ate = lidarpr.absolute_trajectory_error(robust.poses(), truth, aligned=False)
    squared_ate = lidarpr.absolute_trajectory_error(squared.poses(), truth, aligned=False)
    assert robust_ate < after + 0.05
    assert squared_ate > 10 * robust_ate
    errors = robust.loop_edge_errors()
    assert errors.shape == (len(loops) + 1,)
    assert errors[-1] > 50 and errors[:-1].max() < 5


def test_a_saved_graph_loads_with_its_edges_and_estimates(tmp_path):
    truth, odometry, loops = drive()
    graph = graph_of(truth, odometry, loops)
    graph.optimize()
    graph.save(tmp_path / "graph")
    nodes = np.load(tmp_path / "graph" / "nodes.npy")
    edges = np.load(tmp_path / "graph" / "edges.npy")
    assert nodes.shape == (len(truth), 7) and edges.shape == (len(truth) - 1 + len(loops), 46)
    np.testing.assert_allclose(nodes[:, :3], graph.poses()[:, :3, 3], atol=1e-12)
    assert edges[:, 2].sum() == len(loops)  # the loop flags
    loaded = lidarpr.PoseGraph.load(tmp_path / "graph", loop_loss="huber")
    np.testing.assert_allclose(loaded.poses(), graph.poses(), atol=1e-12)
    np.testing.assert_allclose(loaded.loop_edge_errors(), graph.loop_edge_errors(), atol=1e-9)
    edges[0, 1] = 10**6
    np.save(tmp_path / "graph" / "edges.npy", edges)
    with pytest.raises(lidarpr.Error, match="edge 0: to 1e[+]06 is not a node|edge 0: to 1000000 is not a node"):
        lidarpr.PoseGraph.load(tmp_path / "graph")


def test_trajectory_errors_against_closed_forms():
    n = 1000
    truth = np.array([planar(i, 0, 0) for i in range(n)])
    scaled = truth.copy()
    scaled[:, 0, 3] *= 1.01
    x = truth[:, 0, 3]
    assert lidarpr.absolute_trajectory_error(scaled, truth) == pytest.approx(0.01 * x.std(), abs=1e-9)
    assert lidarpr.absolute_trajectory_error(scaled, truth, aligned=False) == pytest.approx(
        0.01 * math.sqrt((x**2).mean()), abs=1e-9)
    # Every segment of L m spans L + 1 m (the devkit's strict rule on 1 m steps).
    expected = [0.01 * (L + 1) / L for f in range(0, n, 10) for L in range(100, 801, 100)
                if f + L + 1 < n]
    error = lidarpr.kitti_relative_error(scaled, truth)
    assert error["segments"] == len(expected)
    assert error["translation_percent"] == pytest.approx(100 * np.mean(expected), abs=1e-9)
    assert error["rotation_deg_per_100m"] == pytest.approx(0, abs=1e-9)


def test_bad_input_is_named():
    graph = lidarpr.PoseGraph()
    graph.add_node(np.eye(4))
    graph.add_node(planar(1, 0, 0))
    with pytest.raises(lidarpr.Error, match="names node 7"):
        graph.add_odometry_edge(0, 7, np.eye(4), np.eye(6))
    with pytest.raises(lidarpr.Error, match=r"information: expected a \(6, 6\) float64 matrix"):
        graph.add_loop_edge(0, 1, np.eye(4), np.eye(3))
    with pytest.raises(lidarpr.Error, match="not positive definite"):
        graph.add_loop_edge(0, 1, np.eye(4), np.zeros((6, 6)))
    with pytest.raises(lidarpr.Error, match="T_from_to: not a rigid transform"):
        graph.add_loop_edge(0, 1, 2 * np.eye(4), np.eye(6))
    with pytest.raises(lidarpr.Error, match="loop_loss 'tukey'"):
        lidarpr.PoseGraph(loop_loss="tukey")
    with pytest.raises(lidarpr.Error, match=r"10 estimated poses for 20 ground-truth poses"):
        lidarpr.absolute_trajectory_error(np.tile(np.eye(4), (10, 1, 1)), np.tile(np.eye(4), (20, 1, 1)))
    with pytest.raises(lidarpr.Error, match=r"estimate\[1\]: not a rigid transform"):
        bad = np.tile(np.eye(4), (5, 1, 1))
        bad[1, 0, 0] = np.nan
        lidarpr.kitti_relative_error(bad, np.tile(np.eye(4), (5, 1, 1)))
    assert len(graph) == 2
