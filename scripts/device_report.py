#!/usr/bin/env python3
"""Folds the measurements of scripts/device_check.sh into one JSON.

Inputs: the descriptor-throughput JSON of lidarpr_device_bench, the run folder of the
training measurement (`lidarpr train` in a data-parallel group of one: steps.csv,
epochs.csv, and its log for the all-reduce share), the backbone file (its
linear layers give the FLOPs), the peak GPU memory sampled by nvidia-smi, the card's name.

Model FLOPs of a training step (the MFU numerator), from the backbone's own shapes:
  forward per image = sum over blocks of 2 * N * (weights of the block's linear layers)
                      + 4 * N^2 * D (attention scores and their product with V)
                      + 2 * P * (patch-embedding weights)
  with N tokens (patches P plus class and register tokens) and width D. The backbone is
  frozen under LoRA, so a step needs the forward and the gradient with respect to the
  activations, not the weights: 2 x forward per image (reported as `step_flops`); the
  full-fine-tuning convention, 3 x forward, is reported beside it. Heads and LoRA add under
  1 % and are left out.
"""
import argparse
import csv
import json
import math
import re
import statistics
import sys

# Dense bf16 tensor-core peaks [TFLOP/s] from NVIDIA's data sheets (without sparsity).
BF16_PEAK_TFLOPS = [
    ("H200", 989.0),
    ("H100 NVL", 835.0),
    ("H100 PCIe", 756.0),
    ("H100", 989.0),  # SXM5 (HBM3); names like "NVIDIA H100 80GB HBM3"
    ("A100", 312.0),
    ("L40S", 362.0),
]


def bf16_peak(card):
    for key, peak in BF16_PEAK_TFLOPS:
        if key in card:
            return peak
    return None


def backbone_forward_flops(path, height, width):
    import torch  # the machine's Python with torch: the export script needs it too

    module = torch.jit.load(path, map_location="cpu")
    patch = int(module.patch_size)
    dim = int(module.embed_dim)
    state = module.state_dict()
    patches = (height // patch) * (width // patch)
    extra = 1 + sum(int(t.shape[1]) for name, t in state.items()
                    if name.endswith("storage_tokens") or name.endswith("register_tokens"))
    tokens = patches + extra
    linear = 0
    embed = 0
    for name, tensor in state.items():
        if not name.endswith("weight") or tensor.dim() < 2:
            continue
        if name.startswith("blocks."):
            linear += tensor.numel()
        elif "patch_embed" in name:
            embed += tensor.numel()
    depth = int(module.depth)
    attention = depth * 4 * tokens * tokens * dim
    return 2 * tokens * linear + attention + 2 * patches * embed, tokens


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--describe", required=True, help="JSON of lidarpr_device_bench")
    parser.add_argument("--run", required=True, help="run folder of the training measurement")
    parser.add_argument("--train-log", required=True, help="its console log (the all-reduce share)")
    parser.add_argument("--backbone", required=True)
    parser.add_argument("--height", type=int, required=True)
    parser.add_argument("--width", type=int, required=True)
    parser.add_argument("--images-per-step", type=int, required=True)
    parser.add_argument("--card", default="", help="GPU name (nvidia-smi); empty on the CPU")
    parser.add_argument("--peak-memory-mib", type=float, default=-1)
    parser.add_argument("--skipped", action="append", default=[])
    parser.add_argument("--out", required=True)
    args = parser.parse_args()

    with open(args.describe) as f:
        report = {"describe": json.load(f)}
    steps = read_csv(f"{args.run}/steps.csv")
    epochs = read_csv(f"{args.run}/epochs.csv")
    if len(steps) < 2:
        sys.exit(f"device_report.py: {args.run}/steps.csv has {len(steps)} steps; need 2 or more")
    # The first step pays for CUDA's lazy initialisation and the allocator's growth.
    seconds = [float(s["seconds"]) for s in steps[1:]]
    step_s = statistics.median(seconds)
    forward, tokens = backbone_forward_flops(args.backbone, args.height, args.width)
    step_flops = 2 * forward * args.images_per_step
    train = {
        "images_per_step": args.images_per_step,
        "tokens_per_image": tokens,
        "steps_measured": len(seconds),
        "step_s_median": step_s,
        "step_s_mean": statistics.fmean(seconds),
        "images_per_s": args.images_per_step / step_s,
        "data_wait_share": float(epochs[-1]["data_wait_share"]),
        "forward_flops_per_image": forward,
        "step_flops": step_flops,
        "achieved_tflops": step_flops / step_s / 1e12,
        "achieved_tflops_full_finetune_convention": 1.5 * step_flops / step_s / 1e12,
    }
    with open(args.train_log) as f:
        shares = re.findall(r"all-reduce ([0-9.]+)% \((\d+) ranks?\)", f.read())
    if shares:
        train["all_reduce_share"] = float(shares[-1][0]) / 100.0
        train["world_size"] = int(shares[-1][1])
    else:
        args.skipped.append("all-reduce share: the training log has no data-parallel epoch line")
    if args.peak_memory_mib >= 0:
        train["peak_gpu_memory_mib"] = args.peak_memory_mib
    peak = bf16_peak(args.card) if args.card else None
    report["card"] = args.card or "none (CPU)"
    if peak:
        train["bf16_peak_tflops"] = peak
        train["mfu"] = train["achieved_tflops"] / peak
        train["mfu_full_finetune_convention"] = train["achieved_tflops_full_finetune_convention"] / peak
    elif args.card:
        args.skipped.append(f"MFU: no bf16 peak on record for the card '{args.card}'")
    else:
        args.skipped.append("MFU: no GPU (the CPU has no bf16 tensor-core peak to compare with)")
    report["train_step"] = train
    report["skipped"] = args.skipped + report["describe"].get("skipped", [])
    text = json.dumps(report, indent=2) + "\n"
    with open(args.out + ".partial", "w") as f:
        f.write(text)
    import os

    os.replace(args.out + ".partial", args.out)
    print(f"train step: {step_s * 1000:.1f} ms median over {len(seconds)} steps, "
          f"{train['images_per_s']:.1f} images/s, data wait {100 * train['data_wait_share']:.1f} %, "
          f"{train['achieved_tflops']:.2f} TFLOP/s"
          + (f", MFU {100 * train['mfu']:.1f} %" if "mfu" in train else ""))
    for reason in report["skipped"]:
        print(f"left out: {reason}")
    if not math.isfinite(step_s) or step_s <= 0:
        sys.exit("device_report.py: the step time is not positive")


if __name__ == "__main__":
    main()
