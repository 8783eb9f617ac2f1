"""lidarpr.read_scan against the file formats' definitions (docs/dataset-formats)."""

import numpy as np
import pytest

import lidarpr


def test_kitti_scan_is_the_files_float32_records(kitti_scans):
    path = kitti_scans[0]
    points = lidarpr.read_scan(path)
    expected = np.fromfile(path, dtype=np.float32).reshape(-1, 4)
    assert points.dtype == np.float32 and points.shape == expected.shape
    np.testing.assert_array_equal(points, expected)
    assert points.flags.c_contiguous and points.flags.owndata is False  # handed over, not copied
    by_name = lidarpr.read_scan(str(path), format="kitti", fields=True)
    np.testing.assert_array_equal(by_name["points"], expected)
    assert by_name["ring"] is None and by_name["time"] is None


def test_nclt_scan_decodes_the_uint16_records(shared):
    path = next((shared / "nclt").rglob("*.bin"))
    raw = np.fromfile(path, dtype=np.dtype([("x", "<u2"), ("y", "<u2"), ("z", "<u2"),
                                            ("i", "u1"), ("l", "u1")]))
    metric = lambda v: v.astype(np.float64) * 0.005 - 100.0  # noqa: E731 (the format's scale)
    scan = lidarpr.read_scan(path, format="nclt", fields=True)
    points = scan["points"]
    assert points.shape == (len(raw), 4)
    # The paper's axes: (x, -y, -z) of the file's.
    np.testing.assert_allclose(points[:, 0], metric(raw["x"]), atol=1e-5)
    np.testing.assert_allclose(points[:, 1], -metric(raw["y"]), atol=1e-5)
    np.testing.assert_allclose(points[:, 2], -metric(raw["z"]), atol=1e-5)
    np.testing.assert_allclose(points[:, 3], raw["i"] / 255.0, atol=1e-6)
    assert scan["ring"].dtype == np.uint16
    np.testing.assert_array_equal(scan["ring"], raw["l"])
    raw_axes = lidarpr.read_scan(path, format="nclt", nclt_axes="raw")
    np.testing.assert_allclose(raw_axes[:, 2], metric(raw["z"]), atol=1e-5)


def test_bad_scan_input_is_a_lidarpr_error(tmp_path, kitti_scans):
    with pytest.raises(lidarpr.Error, match="nowhere.bin"):
        lidarpr.read_scan(tmp_path / "nowhere.bin")
    text = tmp_path / "scan.txt"
    text.write_text("1 2 3\n")
    with pytest.raises(lidarpr.Error, match="cannot tell the scan format.*kitti, nclt"):
        lidarpr.read_scan(text)
    with pytest.raises(lidarpr.Error, match="bogus"):
        lidarpr.read_scan(kitti_scans[0], format="bogus")
    truncated = tmp_path / "truncated.bin"
    truncated.write_bytes(kitti_scans[0].read_bytes()[:1000 * 16 + 5])
    with pytest.raises(lidarpr.Error, match="truncated.bin"):
        lidarpr.read_scan(truncated)
    assert issubclass(lidarpr.Error, ValueError)


def test_helipr_records_decode_as_the_format_defines(tmp_path):
    # Velodyne (VLP-16): 22-byte packed records f32 x, y, z, intensity; u16 ring; f32 time [s].
    velodyne = np.zeros(3, dtype=np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"),
                                            ("i", "<f4"), ("ring", "<u2"), ("t", "<f4")]))
    velodyne["x"], velodyne["y"], velodyne["z"] = [1.5, -2.0, 3.25], [0.5, 4.0, -1.0], [0.1, 0.2, 0.3]
    velodyne["i"], velodyne["ring"], velodyne["t"] = [10, 20, 30], [0, 7, 15], [0.0, 0.05, 0.099]
    path = tmp_path / "velodyne.bin"
    velodyne.tofile(path)
    scan = lidarpr.read_scan(path, format="helipr_velodyne", fields=True)
    np.testing.assert_array_equal(scan["points"][:, 0], velodyne["x"])
    np.testing.assert_array_equal(scan["points"][:, 3], velodyne["i"])
    np.testing.assert_array_equal(scan["ring"], velodyne["ring"])
    np.testing.assert_array_equal(scan["time"], velodyne["t"])
    # Ouster: 26-byte records f32 x, y, z, intensity; u32 t [ns]; u16 reflectivity, ring, ambient.
    ouster = np.zeros(2, dtype=np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("i", "<f4"),
                                          ("t", "<u4"), ("refl", "<u2"), ("ring", "<u2"),
                                          ("amb", "<u2")]))
    ouster["x"], ouster["t"], ouster["ring"] = [7.0, 8.0], [0, 50_000_000], [3, 127]
    path = tmp_path / "ouster.bin"
    ouster.tofile(path)
    scan = lidarpr.read_scan(path, format="helipr_ouster", fields=True)
    np.testing.assert_array_equal(scan["points"][:, 0], [7.0, 8.0])
    np.testing.assert_array_equal(scan["ring"], [3, 127])
    np.testing.assert_allclose(scan["time"], [0.0, 0.05], rtol=1e-6)
    with pytest.raises(lidarpr.Error, match="velodyne.bin"):  # 22-byte records, not 26
        lidarpr.read_scan(tmp_path / "velodyne.bin", format="helipr_ouster")


def test_log_levels_are_named():
    lidarpr.set_log_level("warning")
    lidarpr.set_log_level("info")
    with pytest.raises(lidarpr.Error, match="unknown level 'loud'"):
        lidarpr.set_log_level("loud")
