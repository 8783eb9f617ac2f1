"""lidarpr.open_sequence on a robot's recording: a ROS 1 bag of the real KITTI 00 scans
written by ROS's own writer (python3-rosbag, tests/rosbag/write_ros1_bag.py), read back as
the KITTI files it was made of."""

import importlib.util
import subprocess
import sys

import numpy as np
import pytest

import lidarpr
from conftest import SOURCE_DIR, skip_or_fail
from test_sequence_and_torch import velodyne_poses

BASE_EPOCH_S = 1317646000  # tests/rosbag/kitti_source.py


@pytest.fixture(scope="module")
def bag(shared, tmp_path_factory):
    if importlib.util.find_spec("rosbag") is None:
        skip_or_fail("python3-rosbag is not installed (scripts/install_deps.sh installs it)")
    folder = tmp_path_factory.mktemp("bags")
    subprocess.run([sys.executable, str(SOURCE_DIR / "tests" / "rosbag" / "write_ros1_bag.py"),
                    "--shared", str(shared.parent), "--out", str(folder / "three.bag"),
                    "--limit", "3", "--compression", "bz2", "--layout", "velodyne",
                    "--poses", "tf"], check=True)
    return folder


def bag_config(folder, **topics):
    overrides = [f"dataset.format=rosbag", f"dataset.root={folder}", "dataset.sensor.model=hdl64e"]
    overrides += [f"dataset.topics.{key}={value}" for key, value in topics.items()]
    return lidarpr.load_config(overrides=overrides)


def test_a_bag_reads_as_the_kitti_files(bag, shared, kitti_scans):
    sequence = lidarpr.open_sequence(bag_config(bag, points="/points", poses="/tf"), "three")
    assert sequence.id == "rosbag/three" and len(sequence) == 3 and sequence.has_poses
    np.testing.assert_array_equal(sequence.frame_ids, [0, 1, 2])
    ids = [int(p.stem) for p in kitti_scans[:3]]
    times = np.loadtxt(shared / "kitti" / "sequences" / "00" / "times.txt")[ids]
    np.testing.assert_allclose(sequence.timestamps, BASE_EPOCH_S + times, rtol=0, atol=1e-6)
    # Through tf: odom -> base_link, then the /tf_static base_link -> velodyne.
    np.testing.assert_allclose(sequence.poses, velodyne_poses(shared / "kitti")[ids], atol=1e-6)
    for i in range(3):
        np.testing.assert_array_equal(sequence[i], lidarpr.read_scan(kitti_scans[i]))


def test_a_topic_that_is_not_there_is_named(bag):
    with pytest.raises(lidarpr.Error, match="has no topic '/velodyne_points'; its topics: "):
        lidarpr.open_sequence(bag_config(bag, points="/velodyne_points"), "three")
    with pytest.raises(lidarpr.Error, match="recording 'four' not found"):
        lidarpr.open_sequence(bag_config(bag), "four")
