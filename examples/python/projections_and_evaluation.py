#!/usr/bin/env python3
"""lidarpr from Python: a KITTI scan's four projections, a bank, your own descriptors.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/projections_and_evaluation.py \
        --scan ../shared/data/kitti/sequences/00/velodyne/000000.bin \
        --trajectory ../shared/data/trajectories/kitti_00_poses.txt --out /tmp/lidarpr-example

Writes projections.png (the four projections' channels), pr_curves.png (precision-recall of
two describers under both protocols) and prints the metrics. With MPLBACKEND=Agg it runs
headless (the test suite runs it so).
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import lidarpr  # noqa: E402


def show_projections(points, out):
    projector = lidarpr.Projector()  # the defaults; lidarpr.load_config(path) for yours
    kinds = ["bev", "polar", "range", "front"]
    figure, axes = plt.subplots(len(kinds), 3, figsize=(12, 12), constrained_layout=True)
    for row, kind in enumerate(kinds):
        tensor = projector.project(points, kind)  # [C, H, W] float32 in [0, 1]
        for channel, name in enumerate(projector.channels(kind)):
            axis = axes[row, channel]
            axis.imshow(tensor[channel], cmap="viridis", vmin=0, vmax=1, aspect="auto")
            axis.set_title(f"{kind}: {name}  {tensor.shape[1]}x{tensor.shape[2]}")
            axis.set_xticks([])
            axis.set_yticks([])
    figure.savefig(out / "projections.png", dpi=80)
    plt.close(figure)


def kitti_poses(path):
    rows = np.loadtxt(path)
    poses = np.tile(np.eye(4), (len(rows), 1, 1))
    poses[:, :3, :] = rows.reshape(-1, 3, 4)
    return poses


def my_descriptors(poses, noise, seed=0):
    """Stands for any method of yours: one row per frame, any dimension."""
    rng = np.random.default_rng(seed)
    clean = np.sin(poses[:, :3, 3] / 20.0 @ rng.normal(size=(3, 64)))
    return (clean + noise * rng.normal(size=clean.shape)).astype(np.float32)


def plot_curves(results, out):
    figure, axes = plt.subplots(1, 2, figsize=(11, 4.5), constrained_layout=True)
    styles = ["-", "--", ":", "-."]
    for axis, protocol in zip(axes, ["paper", "loop_closure"]):
        for k, (label, result) in enumerate(results.items()):
            curve = result["curves"][protocol]
            axis.plot(curve["recall"], curve["precision"], styles[k % len(styles)],
                      color=f"C{k}", label=f"{label} (max-F1 {curve['max_f1']:.3f})")
        axis.set_title(f"protocol: {protocol}")
        axis.set_xlabel("recall")
        axis.set_ylabel("precision")
        axis.set_xlim(0, 1)
        axis.set_ylim(0, 1.02)
        axis.grid(alpha=0.3)
    # one legend below both axes, never over the curves
    handles, labels = axes[0].get_legend_handles_labels()
    figure.legend(handles, [label.split(" (")[0] for label in labels], loc="lower center",
                  bbox_to_anchor=(0.5, -0.1), ncol=len(results))
    figure.savefig(out / "pr_curves.png", dpi=80, bbox_inches="tight")
    plt.close(figure)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scan", type=pathlib.Path, required=True, help="a KITTI .bin scan")
    parser.add_argument("--trajectory", type=pathlib.Path, required=True,
                        help="KITTI poses file; its times file beside it (kitti_00_times.txt)")
    parser.add_argument("--out", type=pathlib.Path, required=True, help="output folder")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    lidarpr.set_log_level("warning")  # the C++ side's info lines off

    points = lidarpr.read_scan(args.scan)  # (N, 4) float32: x, y, z [m], intensity
    print(f"{args.scan.name}: {len(points)} points")
    show_projections(points, args.out)

    poses = kitti_poses(args.trajectory)
    times = np.loadtxt(str(args.trajectory).replace("_poses", "_times"))
    results = {}
    for label, noise in [("clean", 0.05), ("noisy", 1.0)]:
        # Your own descriptors under lidarpr's protocol, in three lines:
        bank = lidarpr.Bank(my_descriptors(poses, noise), poses, times, sequence="00")
        results[label] = lidarpr.evaluate(bank)
        print(f"{label}: {results[label]['summary']}")
    # A bank on disk (as `lidarpr export` writes them), read back and evaluated again.
    bank.save(args.out / "bank")
    again = lidarpr.evaluate(lidarpr.load_bank(args.out / "bank"))
    assert again["metrics"]["recall_at"] == results["noisy"]["metrics"]["recall_at"]
    plot_curves(results, args.out)
    print(f"wrote {args.out / 'projections.png'} and {args.out / 'pr_curves.png'}")


if __name__ == "__main__":
    main()
