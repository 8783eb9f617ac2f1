"""Scan Context from Python against the IROS 2018 definition, on real KITTI scans."""

import numpy as np

import lidarpr


def reference_matrix(points, rings=20, sectors=60, max_radius=80.0, lidar_height=2.0):
    """Bin (ring i, sector j), 1-based: i = ceil(r / R * Nr), j = ceil(a / 360 * Ns), clamped
    to [1, N]; the bin's value is its highest z + h, 0 when empty."""
    x, y, z = (points[:, k].astype(np.float64) for k in range(3))
    r = np.hypot(x, y)
    keep = r <= max_radius
    a = np.degrees(np.arctan2(y[keep], x[keep]))
    a[a < 0] += 360.0
    i = np.clip(np.ceil(r[keep] / max_radius * rings).astype(int), 1, rings) - 1
    j = np.clip(np.ceil(a / 360.0 * sectors).astype(int), 1, sectors) - 1
    m = np.full(rings * sectors, -np.inf)
    np.maximum.at(m, i * sectors + j, z[keep] + lidar_height)
    m[np.isinf(m)] = 0
    return m.reshape(rings, sectors)


def reference_distance_at(q, c, shift):
    """1 - mean cosine of the column pairs that are both non-empty, c shifted right."""
    c = np.roll(c, shift, axis=1)
    nq, nc = np.linalg.norm(q, axis=0), np.linalg.norm(c, axis=0)
    used = (nq > 0) & (nc > 0)
    if not used.any():
        return 1.0
    return 1.0 - np.mean((q * c).sum(axis=0)[used] / (nq[used] * nc[used]))


def test_matrices_keys_and_distances_match_the_definition(kitti_scans):
    scans = [lidarpr.read_scan(p) for p in kitti_scans[:4]]
    contexts = [lidarpr.make_scan_context(s) for s in scans]
    for scan, context in zip(scans, contexts):
        ref = reference_matrix(scan)
        assert context.matrix.shape == (20, 60)
        np.testing.assert_array_equal(context.matrix, ref.astype(np.float32))
        np.testing.assert_allclose(context.ring_key(), ref.mean(axis=1), atol=1e-5)
        np.testing.assert_allclose(context.sector_key(), ref.mean(axis=0), atol=1e-5)
    for a in range(len(contexts)):
        for b in range(len(contexts)):
            distance, shift = lidarpr.scan_context_distance(contexts[a], contexts[b])
            q, c = contexts[a].matrix.astype(np.float64), contexts[b].matrix.astype(np.float64)
            assert abs(distance - reference_distance_at(q, c, shift)) < 1e-6
            brute = min(reference_distance_at(q, c, s) for s in range(60))
            assert distance >= brute - 1e-9
            if a == b:
                assert distance < 1e-6 and shift == 0


def test_a_turned_scan_is_found_at_its_shift(kitti_scans):
    points = lidarpr.read_scan(kitti_scans[0])
    yaw = np.radians(60.0)  # 10 sectors of 6 degrees
    turned = points.copy()
    turned[:, 0] = np.cos(yaw) * points[:, 0] - np.sin(yaw) * points[:, 1]
    turned[:, 1] = np.sin(yaw) * points[:, 0] + np.cos(yaw) * points[:, 1]
    distance, shift = lidarpr.scan_context_distance(lidarpr.make_scan_context(turned),
                                                    lidarpr.make_scan_context(points))
    assert shift == 10 and distance < 0.05


def test_the_config_sets_the_shape():
    config = lidarpr.load_config(overrides=["scan_context.rings=10", "scan_context.sectors=30"])
    context = lidarpr.make_scan_context(np.ones((10, 4), np.float32), config)
    assert context.matrix.shape == (10, 30)
