#!/usr/bin/env bash
# Loop closures that correct a trajectory (docs/benchmarks.md, section loop): for each KITTI
# trajectory given (default 00 05 08), simulates configs/loop_kitti_trajectory.yaml along it,
# replays session 00 with drifting odometry through the recognizer (the tiny backbone, then
# Scan Context; fast_gicp verification) and the pose graph, and prints a Markdown table: ATE (after SE(3)
# alignment) and KITTI relative error of odometry alone and optimised, the closures in the
# graph and the wrong ones left within the loss scale, and, with three false closures
# injected on purpose, the optimised ATE with the Cauchy loss and without a robust loss
# (verification inside process(): every candidate verified, the run repeatable); then, with
# verification in the worker as a robot runs it, per-scan latency without and with the
# optimisation, and one optimisation's cost.
#   bash scripts/loop_trajectory_benchmark.sh [00 05 08] [-- extra --set overrides]
set -euo pipefail
cd "$(dirname "$0")/.."
LIDARPR=${LIDARPR:-./build/lidarpr}
PYTHON=${LIDARPR_PYTHON:-/usr/bin/python3}
CONFIG=configs/loop_kitti_trajectory.yaml
export LIDARPR_LOOP_DATA=${LIDARPR_LOOP_DATA:-data/loop_kitti}
export LIDARPR_OUTPUTS=${LIDARPR_OUTPUTS:-outputs}
export LIDARPR_SHARED=${LIDARPR_SHARED:-../shared}
TRAJECTORIES=()
while [[ $# -gt 0 && "$1" != "--" ]]; do TRAJECTORIES+=("$1"); shift; done
[[ $# -gt 0 ]] && shift
SETS=("$@")
[[ ${#TRAJECTORIES[@]} -gt 0 ]] || TRAJECTORIES=(00 05 08)
mkdir -p "${LIDARPR_LOOP_DATA}"
[[ -f "${LIDARPR_LOOP_DATA}/dinov3_tiny.pt" ]] ||
  "${PYTHON}" scripts/export_dinov3.py --random-init --preset tiny --seed 1024 \
    --output "${LIDARPR_LOOP_DATA}/dinov3_tiny.pt" >/dev/null

newest() { ls -td "${LIDARPR_OUTPUTS}/loop_kitti_${LIDARPR_TRAJECTORY}"/*/ | head -n 1; }
replay() { "${LIDARPR}" loop "${CONFIG}" --sequence 00 "$@" "${SETS[@]}" >/dev/null; newest; }

rows=()
for trajectory in "${TRAJECTORIES[@]}"; do
  export LIDARPR_TRAJECTORY=${trajectory}
  data="${LIDARPR_LOOP_DATA}/kitti_${trajectory}"
  [[ -d "${data}/sequences/00" ]] || "${LIDARPR}" simulate "${CONFIG}" "${SETS[@]}" >/dev/null
  # Scan Context's threshold: calibrated on session 01 (no radius gate, no verification) at
  # loop.calibration's default, precision 0.99.
  "${LIDARPR}" loop calibrate "${CONFIG}" --sequence 01 --set describer=scan_context \
    --set loop.policy.radius_gate=false --set "loop.threshold_file=${data}/scan_context_threshold.json" \
    "${SETS[@]}" >/dev/null
  sc_threshold=$("${PYTHON}" -c "import json,sys; print(json.load(open(sys.argv[1]))['threshold'])" \
    "${data}/scan_context_threshold.json")
  for describer in model scan_context; do
    chosen=()
    [[ ${describer} == scan_context ]] &&
      chosen=(--set describer=scan_context --set "loop.policy.threshold=${sc_threshold}")
    # Latency: verification in the worker (the default), without and with the graph.
    plain=$(replay "${chosen[@]}" --set pose_graph.optimize=false)
    timed=$(replay "${chosen[@]}")
    # Trajectories: verification inside process(), so that every candidate is verified and
    # a run repeats exactly (the worker's queue drops candidates as the timing falls).
    sync=("${chosen[@]}" --set loop.policy.verification.asynchronous=false)
    optimized=$(replay "${sync[@]}")
    cauchy=- squared=-
    if [[ ${describer} == model ]]; then
      cauchy=$(replay "${sync[@]}" --set pose_graph.inject_false_closures=3)
      squared=$(replay "${sync[@]}" --set pose_graph.inject_false_closures=3 \
        --set pose_graph.solver.loop_loss=none)
    fi
    rows+=("${trajectory} ${describer} ${plain} ${timed} ${optimized} ${cauchy} ${squared}")
  done
done

"${PYTHON}" - "${rows[@]}" <<'PY'
import json, sys
def load(run):
    return json.load(open(run + "metrics.json"))
table, latency = [], []
for row in sys.argv[1:]:
    trajectory, describer, plain, timed, optimized, cauchy, squared = row.split()
    m, p, q = load(optimized), load(plain), load(timed)
    g = m["pose_graph"]
    o, t = g["odometry"], g["optimized"]
    injected = "- | -"
    if cauchy != "-":
        c, s = load(cauchy)["pose_graph"], load(squared)["pose_graph"]
        injected = (f"{c['optimized']['ate_aligned_m']:.2f} ({c['wrong_closures_within_loss_scale']}) | "
                    f"{s['optimized']['ate_aligned_m']:.2f}")
    table.append(
        f"| {trajectory} | {describer} | {g['nodes']} | {m['threshold']:.4f} | {o['ate_aligned_m']:.2f} | "
        f"{o['kitti_translation_percent']:.2f} / {o['kitti_rotation_deg_per_100m']:.2f} | "
        f"{t['ate_aligned_m']:.2f} | {o['ate_aligned_m'] / t['ate_aligned_m']:.1f}x | "
        f"{t['ate_from_first_pose_m']:.2f} | {t['kitti_translation_percent']:.2f} / "
        f"{t['kitti_rotation_deg_per_100m']:.2f} | {g['closures']} | {g['wrong_closures']} | "
        f"{g['wrong_closures_within_loss_scale']} | {injected} |")
    lp, lo = p["latency"]["total"], q["latency"]["total_with_optimization"]
    opt = q["pose_graph"]["optimize"]
    latency.append(
        f"| {trajectory} | {describer} | {p['true_positives'] + p['false_positives']} | "
        f"{lp['p50_ms']:.1f} / {lp['p95_ms']:.1f} | {lo['p50_ms']:.1f} / {lo['p95_ms']:.1f} / "
        f"{lo['max_ms']:.1f} | {opt['p50_ms']:.1f} / {opt['p95_ms']:.1f} / {opt['max_ms']:.1f} |")
print("| trajectory | describer | scans | threshold | odometry ATE [m] | odometry KITTI [% / deg/100 m] | "
      "optimised ATE [m] | ATE ratio | optimised ATE from the first pose [m] | optimised KITTI "
      "[% / deg/100 m] | closures | wrong | wrong within the loss scale | 3 injected, Cauchy: "
      "ATE [m] (wrong within scale) | 3 injected, no robust loss: ATE [m] |")
print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
print("\n".join(table))
print()
print("| trajectory | describer | accepted closures | per scan without optimisation p50 / p95 [ms] | "
      "with optimisation p50 / p95 / max [ms] | one optimisation p50 / p95 / max [ms] |")
print("|---|---|---:|---:|---:|---:|")
print("\n".join(latency))
PY
