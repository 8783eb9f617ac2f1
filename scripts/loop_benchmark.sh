#!/usr/bin/env bash
# What each part of the loop-closure policy contributes (docs/benchmarks.md, section loop):
# simulates configs/loop_benchmark.yaml, calibrates the threshold on session 01 (max-F1,
# no radius gate), then replays session 00 without and with the radius gate, without and
# with geometric verification (lidarpr's fast_gicp in the worker thread; PCL's ICP inside
# process(), as before issue 32, for reference), at that one threshold. Prints a Markdown
# table: process() latency (what the sensor's thread waits) and, over the verified scans, the
# time until the verdict is delivered.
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
echo "| radius gate | verification | precision | recall | F1 | TP | FP | FN | process() p50 / p95 [ms] | verdict p50 / p95 [ms] | verified | queue full |"
echo "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for run_spec in "false none true" "false fast_gicp true" "true none true" "true fast_gicp true" \
  "true icp false"; do
  read -r gate verification asynchronous <<<"${run_spec}"
  "${LIDARPR}" loop "${CONFIG}" --sequence 00 --set "loop.policy.radius_gate=${gate}" \
    --set "loop.policy.verification.method=${verification}" \
    --set "loop.policy.verification.asynchronous=${asynchronous}" "${SETS[@]}" >/dev/null
  run=$(ls -td "${runs}"/*/ | head -n 1)
  "${PYTHON}" - "${run}" "${gate}" "${verification}" "${asynchronous}" <<'PY'
import csv, json, sys
m = json.load(open(sys.argv[1] + "metrics.json"))
rows = list(csv.DictReader(open(sys.argv[1] + "loops.csv")))
verified = sum(r["verified"] == "1" for r in rows)
t, d = m["latency"]["total"], m["latency"]["verdict"]
name = {"none": "none", "fast_gicp": "fast_gicp (worker)", "icp": "PCL ICP (in process())"}
name = name[sys.argv[3]]
verdict = f"{d['p50_ms']:.1f} / {d['p95_ms']:.1f}" if verified else "-"
print(f"| {'on' if sys.argv[2] == 'true' else 'off'} | {name} | {m['precision']:.3f} | "
      f"{m['recall']:.3f} | {m['f1']:.3f} | {m['true_positives']} | {m['false_positives']} | "
      f"{m['false_negatives']} | {t['p50_ms']:.1f} / {t['p95_ms']:.1f} | {verdict} | "
      f"{verified} | {m['verification']['rejected_queue_full']} |")
PY
done
