#!/usr/bin/python3
"""Times the paper's Python projection pipeline (numpy + scikit-learn KD-tree) on the real
KITTI sample, stage by stage, so the C++ figures in docs/benchmarks.md (section projection) can be
set against it in the same run (same scans, same machine, one thread).

Stages, as in the paper's released code (re-implemented here, not copied):
  load      np.fromfile of the .bin
  roi       ROI box x, y in (-40, 40), z in (-1.5, 1.5)
  curvature sklearn KDTree, K = 30 nearest (the point included), covariance / (K - 1),
            lambda_min / trace via np.linalg.eigvalsh, min-max per scan
  bev, polar, range, front: the four projections at 256x256, 256x256, 96x512 (64 native
            rows, resized bilinearly), 96x256, three channels, last write / nearest.

Usage: /usr/bin/python3 scripts/bench_projection_python.py [--scans N] [--shared DIR]
Pins numpy/BLAS and scikit-learn to one thread (set before numpy is imported).
"""
import argparse
import os
import sys
import time

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = "1"

import numpy as np  # noqa: E402
from sklearn.neighbors import KDTree  # noqa: E402

ELEVATIONS = np.linspace(2.0, -24.8, 64)  # the paper's HDL-64E table


def minmax(v):
    lo, hi = v.min(), v.max()
    return (v - lo) / (hi - lo) if hi > lo else np.zeros_like(v)


def curvature(xyz, k=30):
    tree = KDTree(xyz)
    _, idx = tree.query(xyz, k=k)
    nb = xyz[idx]                                   # [N, K, 3]
    centred = nb - nb.mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", centred, centred) / (k - 1)
    eig = np.linalg.eigvalsh(cov)                   # ascending
    kappa = eig[:, 0] / np.maximum(eig.sum(axis=1), 1e-12)
    return minmax(kappa)


def raster(rows, cols, h, w, channels, order=None):
    img = np.zeros((len(channels), h, w), np.float32)
    if order is not None:  # nearest wins: write farthest first
        rows, cols = rows[order], cols[order]
        channels = [c[order] for c in channels]
    for c, values in enumerate(channels):
        img[c, rows, cols] = values  # numpy fancy assignment: last write wins
    return img


def bev(xyz, inten, curv, h=256, w=256):
    x, y = xyz[:, 0], xyz[:, 1]
    cols = ((x - x.min()) / (x.max() - x.min()) * (w - 1)).astype(int)
    rows = ((-y - (-y).min()) / ((-y).max() - (-y).min()) * (h - 1)).astype(int)
    return raster(rows, cols, h, w, [minmax(xyz[:, 2]), minmax(inten), curv])


def polar(xyz, inten, curv, h=256, w=256):
    r = np.hypot(xyz[:, 0], xyz[:, 1])
    t = np.arctan2(xyz[:, 1], xyz[:, 0])
    rows = (r / r.max() * (h - 1)).astype(int)
    cols = ((t - t.min()) / (t.max() - t.min()) * (w - 1)).astype(int)
    return raster(rows, cols, h, w, [minmax(xyz[:, 2]), minmax(inten), curv])


def beam_rows(xyz):
    el = np.degrees(np.arctan2(xyz[:, 2], np.hypot(xyz[:, 0], xyz[:, 1])))
    return np.abs(el[:, None] - ELEVATIONS[None, :]).argmin(axis=1)


def resize_rows(img, h):
    """Bilinear resize along rows (columns unchanged), OpenCV's pixel-centre convention."""
    src_h = img.shape[1]
    pos = np.clip((np.arange(h) + 0.5) * src_h / h - 0.5, 0, src_h - 1)
    lo = np.floor(pos).astype(int)
    hi = np.minimum(lo + 1, src_h - 1)
    f = (pos - lo)[None, :, None]
    return img[:, lo, :] * (1 - f) + img[:, hi, :] * f


def range_image(xyz, inten, curv, rng, w=512, h=96):
    t = np.arctan2(xyz[:, 1], xyz[:, 0])
    cols = np.floor(0.5 * (1 - t / np.pi) * w).astype(int) % w
    rows = beam_rows(xyz)
    order = np.argsort(-rng)
    img = raster(rows, cols, 64, w, [rng / rng.max(), minmax(inten), curv], order)
    return resize_rows(img, h)


def front_view(xyz, inten, curv, rng, w=256, h=96, a_min=-45.0, a_max=45.0, r_min=2.0):
    a = np.degrees(np.arctan2(xyz[:, 1], xyz[:, 0]))
    keep = (a >= a_min) & (a <= a_max) & (rng >= r_min)
    xyz, inten, curv, rng, a = xyz[keep], inten[keep], curv[keep], rng[keep], a[keep]
    cols = np.minimum(((a_max - a) / (a_max - a_min) * w).astype(int), w - 1)
    rows = beam_rows(xyz)
    order = np.argsort(-rng)
    img = raster(rows, cols, 64, w, [rng / rng.max(), minmax(inten), curv], order)
    return resize_rows(img, h)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scans", type=int, default=10, help="number of scans (sorted by name)")
    default_shared = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "shared")
    parser.add_argument("--shared", default=os.environ.get("LIDARPR_SHARED_DIR", default_shared))
    args = parser.parse_args()
    folder = os.path.join(args.shared, "data/kitti/sequences/00/velodyne")
    if not os.path.isdir(folder):
        sys.exit(f"error: KITTI sample not found in {folder} (pass --shared)")
    files = sorted(f for f in os.listdir(folder) if f.endswith(".bin"))[: args.scans]
    stages = ["load", "roi", "curvature", "bev", "polar", "range", "front"]
    times = {s: [] for s in stages}
    points = []
    for name in files:
        t = time.perf_counter()
        pts = np.fromfile(os.path.join(folder, name), np.float32).reshape(-1, 4)
        times["load"].append(time.perf_counter() - t)

        t = time.perf_counter()
        x, y, z = pts[:, 0], pts[:, 1], pts[:, 2]
        roi = (x > -40) & (x < 40) & (y > -40) & (y < 40) & (z > -1.5) & (z < 1.5)
        pts = pts[roi]
        xyz = pts[:, :3].astype(np.float64)
        inten = pts[:, 3]
        rng = np.linalg.norm(xyz, axis=1)
        times["roi"].append(time.perf_counter() - t)
        points.append(len(pts))

        t = time.perf_counter()
        curv = curvature(xyz)
        times["curvature"].append(time.perf_counter() - t)

        for stage, fn in (("bev", lambda: bev(xyz, inten, curv)), ("polar", lambda: polar(xyz, inten, curv)),
                          ("range", lambda: range_image(xyz, inten, curv, rng)),
                          ("front", lambda: front_view(xyz, inten, curv, rng))):
            t = time.perf_counter()
            fn()
            times[stage].append(time.perf_counter() - t)

    print(f"Python pipeline (numpy {np.__version__}, scikit-learn KDTree, one thread) on {len(files)} KITTI 00 "
          f"scans, {np.mean(points):.0f} points after the ROI box")
    print(f"{'stage':<12}{'mean ms':>10}{'min ms':>10}")
    total = 0.0
    for s in stages:
        mean, low = 1000 * np.mean(times[s]), 1000 * np.min(times[s])
        if s != "load":
            total += mean
        print(f"{s:<12}{mean:>10.1f}{low:>10.1f}")
    print(f"{'end to end':<12}{total:>10.1f}   (roi + curvature + 4 projections, load excluded)")


if __name__ == "__main__":
    main()
