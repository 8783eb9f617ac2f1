"""Fixtures of the Python tests: the package under test, ../shared and the CLI.

ctest runs each file with PYTHONPATH at the build tree's package, LIDARPR_BINARY at the
CLI and LIDARPR_SOURCE_DIR at the checkout. Under CI=true a test that would skip (no
../shared) fails instead, as the C++ tests do, so a green CI means every test ran.
"""

import os
import pathlib
import subprocess

import numpy as np
import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("LIDARPR_SOURCE_DIR", pathlib.Path(__file__).parents[2]))


def skip_or_fail(reason):
    if os.environ.get("CI", "").lower() in ("1", "true"):
        pytest.fail("CI=true, so this test may not skip: " + reason)
    pytest.skip(reason)


@pytest.fixture(scope="session")
def shared():
    """The real samples beside the checkout (../shared/data)."""
    path = SOURCE_DIR.parent / "shared" / "data"
    if not path.is_dir():
        skip_or_fail("../shared not present beside the checkout")
    return path


@pytest.fixture(scope="session")
def kitti_scans(shared):
    return sorted((shared / "kitti" / "sequences" / "00" / "velodyne").glob("*.bin"))


@pytest.fixture(scope="session")
def cli():
    """Runs the lidarpr CLI; returns the completed process (output in .stdout)."""
    binary = os.environ.get("LIDARPR_BINARY")
    if not binary or not os.access(binary, os.X_OK):
        skip_or_fail("LIDARPR_BINARY does not name the built lidarpr CLI")

    def run(*args, check=True):
        done = subprocess.run([binary, *map(str, args)], stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True)
        if check and done.returncode != 0:
            raise AssertionError(f"lidarpr {' '.join(map(str, args))} exited "
                                 f"{done.returncode}:\n{done.stdout}")
        return done

    return run


def kitti_trajectory(shared, sequence="00"):
    """Poses (N, 4, 4) float64 and times (N,) of a real KITTI trajectory."""
    folder = shared / "trajectories"
    rows = np.loadtxt(folder / f"kitti_{sequence}_poses.txt")
    poses = np.tile(np.eye(4), (len(rows), 1, 1))
    poses[:, :3, :] = rows.reshape(-1, 3, 4)
    times = np.loadtxt(folder / f"kitti_{sequence}_times.txt")
    return poses, times


def place_descriptors(poses, dim=32, noise=0.3, seed=0):
    """Descriptors that depend on the position (so revisits look alike), plus noise."""
    rng = np.random.default_rng(seed)
    projection = rng.normal(size=(3, dim))
    positions = poses[:, :3, 3] / 20.0
    clean = np.sin(positions @ projection)
    return (clean + noise * rng.normal(size=clean.shape)).astype(np.float32)
