"""examples/python runs headless and writes its figures."""

import os
import subprocess
import sys

from conftest import SOURCE_DIR


def test_the_example_runs_headless(shared, tmp_path):
    out = tmp_path / "example"
    done = subprocess.run(
        [sys.executable, SOURCE_DIR / "examples" / "python" / "projections_and_evaluation.py",
         "--scan", shared / "kitti" / "sequences" / "00" / "velodyne" / "000000.bin",
         "--trajectory", shared / "trajectories" / "kitti_00_poses.txt", "--out", out],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        env={**os.environ, "MPLBACKEND": "Agg"})
    assert done.returncode == 0, done.stdout
    assert "000000.bin: 124668 points" in done.stdout
    assert "clean: intra" in done.stdout and "noisy: intra" in done.stdout
    for figure in ("projections.png", "pr_curves.png"):
        assert (out / figure).stat().st_size > 10_000
