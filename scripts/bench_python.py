#!/usr/bin/python3
"""Times the `lidarpr` Python package against the C++ side it wraps (docs/benchmarks.md,
section python): projecting the real KITTI scans, reading a cache frame, evaluating a
15k x 15k bank. Each figure is set beside its C++ counterpart measured in the same run.

    PYTHONPATH=build/python /usr/bin/python3 scripts/bench_python.py [--build build] [--scans 34]

Needs ../shared (the 34 KITTI 00 scans), build/benchmarks/projection_bench and build/lidarpr.
Pins BLAS and OpenMP to one thread, as the C++ benchmarks run single-threaded.
"""
import argparse
import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import time

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = "1"

import numpy as np  # noqa: E402

import lidarpr  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent


def mean_ms(function, calls, rounds=3):
    """Mean wall time of `function()` over `calls` calls [ms], the best of `rounds` rounds
    (Google Benchmark reports the mean of its iterations too)."""
    best = float("inf")
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(calls):
            function()
        best = min(best, (time.perf_counter() - start) * 1e3 / calls)
    return best


def cpp_benchmark(binary, pattern):
    """{name: real time [ms]} of a Google Benchmark run."""
    done = subprocess.run([str(binary), f"--benchmark_filter={pattern}", "--benchmark_format=json",
                           "--benchmark_min_time=0.5"], stdout=subprocess.PIPE, check=True,
                          text=True)
    scale = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}
    return {b["name"]: b["real_time"] * scale[b["time_unit"]]
            for b in json.loads(done.stdout)["benchmarks"]}


def projection_figures(scans, projection_bench):
    projector = lidarpr.Projector()  # the defaults: fast curvature, as BM_EndToEnd/0
    projector.project_all(scans[0])  # builds the projectors
    index = iter(range(10 ** 9))
    per_scan = mean_ms(lambda: projector.project_all(scans[next(index) % len(scans)],
                                                     like_cache=False), 3 * len(scans))
    cpp = cpp_benchmark(projection_bench, "BM_EndToEnd/0$")
    print(f"projection, fast curvature, 4 projections per scan: Python {per_scan:.1f} ms, "
          f"C++ BM_EndToEnd/0 {cpp['BM_EndToEnd/0']:.1f} ms "
          f"({100 * (per_scan / cpp['BM_EndToEnd/0'] - 1):+.1f} %)")
    for threads in (1, 2):
        batch = mean_ms(lambda: projector.project_many(scans, "bev", threads=threads), 1)
        print(f"project_many of {len(scans)} scans (bev), {threads} thread(s): "
              f"{batch / len(scans):.1f} ms per scan")


def cache_figures(scans_dir, cli, work, projection_bench):
    config = work / "cache.yaml"
    config.write_text(f"dataset: {{root: {scans_dir}, sequences: ['00']}}\n"
                      f"cache: {{root: {work / 'cache'}}}\n"
                      f"output: {{root: {work / 'runs'}, progress: 'off'}}\n")
    subprocess.run([str(cli), "cache", "build", str(config)], check=True,
                   stdout=subprocess.DEVNULL)
    (path,) = (work / "cache").rglob("bev-*.lpc")
    cache = lidarpr.open_cache(path)
    n = len(cache)
    index = iter(range(10 ** 9))
    view_ms = mean_ms(lambda: cache.view(next(index) % n), 2000)
    read_ms = mean_ms(lambda: cache[next(index) % n], 2000)
    cpp = cpp_benchmark(projection_bench, "BM_CacheRead/0$")
    print(f"cache frame, BEV [3, 256, 256] float16: view {view_ms * 1e3:.1f} us (no copy; the "
          f"record's checksum verified), decoded to float32 {read_ms * 1e3:.1f} us, C++ "
          f"BM_CacheRead/0 {cpp['BM_CacheRead/0'] * 1e3:.1f} us")


def evaluation_figures(cli, work, shared):
    rows = np.loadtxt(shared / "trajectories" / "kitti_00_poses.txt")
    times = np.loadtxt(shared / "trajectories" / "kitti_00_times.txt")
    # 15k frames: KITTI 00's trajectory three times, 0.1 s apart, as one long session.
    n = 15000
    base = np.tile(np.eye(4), (len(rows), 1, 1))
    base[:, :3, :] = rows.reshape(-1, 3, 4)
    poses = base[np.arange(n) % len(rows)]
    stamps = np.arange(n) * 0.1
    rng = np.random.default_rng(0)
    descriptors = (np.sin(poses[:, :3, 3] / 20.0 @ rng.normal(size=(3, 256)))
                   + 0.3 * rng.normal(size=(n, 256))).astype(np.float32)
    bank = lidarpr.Bank(descriptors, poses, stamps, sequence="00")
    lidarpr.set_log_level("warning")
    python_ms = mean_ms(lambda: lidarpr.evaluate(bank), 1)
    bank.save(work / "bank")
    cli_ms = []
    for _ in range(3):
        start = time.perf_counter()
        subprocess.run([str(cli), "eval", "--bank", str(work / "bank"), "--set",
                        f"output.root={work / 'eval'}", "--set", "output.progress=off", "--set",
                        "eval.plots=false"], check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        cli_ms.append((time.perf_counter() - start) * 1e3)
    seconds = [json.loads(p.read_text())["seconds"] for p in (work / "eval").rglob("metrics.json")]
    print(f"evaluate 15000 x 15000 (intra, D 256): Python {python_ms / 1e3:.2f} s, "
          f"`lidarpr eval --bank` {np.median(cli_ms) / 1e3:.2f} s wall (process, bank read, "
          f"report) of which evaluation {np.median(seconds):.2f} s")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", type=pathlib.Path, default=ROOT / "build")
    parser.add_argument("--shared", type=pathlib.Path, default=ROOT.parent / "shared" / "data")
    parser.add_argument("--scans", type=int, default=34)
    args = parser.parse_args()
    files = sorted((args.shared / "kitti" / "sequences" / "00" / "velodyne").glob("*.bin"))
    scans = [lidarpr.read_scan(f) for f in files[: args.scans]]
    projection_bench = args.build / "benchmarks" / "projection_bench"
    cli = args.build / "lidarpr"
    for needed in (projection_bench, cli):
        if not needed.exists():
            sys.exit(f"bench_python.py: {needed} is missing (build with "
                     "-DLIDARPR_BUILD_BENCHMARKS=ON)")
    print(lidarpr.build_info)
    projection_figures(scans, projection_bench)
    with tempfile.TemporaryDirectory() as work:
        work = pathlib.Path(work)
        cache_figures(args.shared / "kitti", cli, work, projection_bench)
        evaluation_figures(cli, work, args.shared)


if __name__ == "__main__":
    main()
