#!/usr/bin/env bash
# What each part of the loop-closure policy contributes (docs/benchmarks.md, section loop):
# simulates configs/loop_benchmark.yaml, calibrates the threshold on session 01 (max-F1,
# no radius gate), then replays session 00 four times: without and with the radius gate,
# without and with ICP verification, at that one threshold. Prints a Markdown table.
#   bash scripts/loop_benchmark.sh [extra --set overrides for every run]
set -euo pipefail
cd "$(dirname "$0")/.."
LIDARPR=${LIDARPR:-./build/lidarpr}
PYTHON=${LIDARPR_PYTHON:-/usr/bin/python3}
CONFIG=configs/loop_benchmark.yaml
export LIDARPR_LOOP_DATA=${LIDARPR_LOOP_DATA:-data/loop_benchmark}
export LIDARPR_OUTPUTS=${LIDARPR_OUTPUTS:-outputs}
SETS=("$@")
mkdir -p "${LIDARPR_LOOP_DATA}"
[[ -f "${LIDARPR_LOOP_DATA}/dinov3_tiny.pt" ]] ||
  "${PYTHON}" scripts/export_dinov3.py --random-init --preset tiny --seed 1024 \
    --output "${LIDARPR_LOOP_DATA}/dinov3_tiny.pt" >/dev/null
[[ -d "${LIDARPR_LOOP_DATA}/kitti/sequences/01" ]] || "${LIDARPR}" simulate "${CONFIG}" "${SETS[@]}"
"${LIDARPR}" loop calibrate "${CONFIG}" --sequence 01 --set loop.policy.radius_gate=false "${SETS[@]}"
runs="${LIDARPR_OUTPUTS}/loop_benchmark"
echo
echo "| radius gate | verification | precision | recall | F1 | TP | FP | FN | latency p50 / p95 [ms] |"
echo "|---|---|---:|---:|---:|---:|---:|---:|---:|"
for gate in false true; do
  for verification in none icp; do
    "${LIDARPR}" loop "${CONFIG}" --sequence 00 --set "loop.policy.radius_gate=${gate}" \
      --set "loop.policy.verification.method=${verification}" "${SETS[@]}" >/dev/null
    run=$(ls -td "${runs}"/*/ | head -n 1)
    "${PYTHON}" - "${run}metrics.json" "${gate}" "${verification}" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
t = m["latency"]["total"]
print(f"| {'on' if sys.argv[2] == 'true' else 'off'} | {sys.argv[3]} | {m['precision']:.3f} | "
      f"{m['recall']:.3f} | {m['f1']:.3f} | {m['true_positives']} | {m['false_positives']} | "
      f"{m['false_negatives']} | {t['p50_ms']:.1f} / {t['p95_ms']:.1f} |")
PY
  done
done
