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
