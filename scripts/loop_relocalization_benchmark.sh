#!/usr/bin/env bash
# Relocalisation in a prior map (docs/benchmarks.md, section loop): simulates
# configs/loop_kitti_relocalization.yaml along the real KITTI 00 trajectory (sessions 00, 01
# another lane, 02 a reverse drive in the opposite lane), replays session 00 with drifting
# odometry and the pose graph and saves it as the map, then replays 01 and 02 against that
# map with their pose estimates in their own frame (`--relocalize`): where each was located,
# how many of its scans relocalised correctly (relative pose within 1 m and 2 deg of the
# truth) and falsely, and the merged trajectory's ATE in the map's frame. The tiny
# random-init backbone (its threshold set by hand, as in configs/loop_kitti_trajectory.yaml)
# and Scan Context side by side; Scan Context's threshold is calibrated on the validation
# session 03 (reverse, on the map's line) replayed against its map (no radius gate, no
# verification, precision 0.99), not on the sessions it relocalises. Verification inside
# process(): every candidate verified, a run repeatable.
# Describers (LIDARPR_DESCRIBERS, default all three): model (range images, no yaw: each
# candidate from two headings before location), model_reranked (the same re-ranked by its
# column shift, rerank.enabled: candidates carry a yaw; threshold calibrated on 03 as Scan
# Context's) and scan_context. A describer with a yaw is replayed at each budget of
# LIDARPR_YAW_BUDGETS (loop.policy.verification.max_registrations_from_yaw; default "1 0":
# one registration before location, then the budget of a scan with an estimate, 4).
#   bash scripts/loop_relocalization_benchmark.sh [-- extra --set overrides]
set -euo pipefail
cd "$(dirname "$0")/.."
LIDARPR=${LIDARPR:-./build/lidarpr}
PYTHON=${LIDARPR_PYTHON:-/usr/bin/python3}
CONFIG=configs/loop_kitti_relocalization.yaml
export LIDARPR_LOOP_DATA=${LIDARPR_LOOP_DATA:-data/loop_kitti}
export LIDARPR_OUTPUTS=${LIDARPR_OUTPUTS:-outputs}
export LIDARPR_SHARED=${LIDARPR_SHARED:-../shared}
export LIDARPR_TRAJECTORY=00
[[ $# -gt 0 && "$1" == "--" ]] && shift
SETS=("$@")
mkdir -p "${LIDARPR_LOOP_DATA}"
[[ -f "${LIDARPR_LOOP_DATA}/dinov3_tiny.pt" ]] ||
  "${PYTHON}" scripts/export_dinov3.py --random-init --preset tiny --seed 1024 \
    --output "${LIDARPR_LOOP_DATA}/dinov3_tiny.pt" >/dev/null
data="${LIDARPR_LOOP_DATA}/relocalization_00"
[[ -d "${data}/sequences/03" ]] || "${LIDARPR}" simulate "${CONFIG}" "${SETS[@]}" >/dev/null

newest() { ls -td "${LIDARPR_OUTPUTS}/loop_relocalization_00"/*/ | head -n 1; }
replay() {
  "${LIDARPR}" loop "${CONFIG}" --optimize --set loop.policy.verification.asynchronous=false \
    "$@" "${SETS[@]}" >/dev/null
  newest
}

# A describer's threshold at loop.calibration's default (precision 0.99) on session 03:
# replayed alone, for the map session's own closures; against the map, for relocalisation.
calibrate() {
  "${LIDARPR}" loop calibrate "${CONFIG}" --sequence 03 --set loop.policy.radius_gate=false \
    --set "loop.threshold_file=${data}/calibrated_threshold.json" "$@" "${SETS[@]}" >/dev/null
  "${PYTHON}" -c "import json,sys; print(json.load(open(sys.argv[1]))['threshold'])" \
    "${data}/calibrated_threshold.json"
}

rows=()
for describer in ${LIDARPR_DESCRIBERS:-model model_reranked scan_context}; do
  kind=() budgets=(-)
  case ${describer} in
    model) ;;
    model_reranked) kind=(--set rerank.enabled=true) ;;
    scan_context) kind=(--set describer=scan_context) ;;
    *) echo "unknown describer ${describer} (model, model_reranked, scan_context)" >&2; exit 1 ;;
  esac
  chosen=("${kind[@]}")
  if [[ ${describer} != model ]]; then
    chosen+=(--set "loop.policy.threshold=$(calibrate "${kind[@]}")")
    read -r -a budgets <<<"${LIDARPR_YAW_BUDGETS:-1 0}"
  fi
  map_run=$(replay --sequence 00 --save-map "${chosen[@]}")
  [[ ${describer} != model ]] &&
    chosen=("${kind[@]}" --set "loop.policy.threshold=$(calibrate --map "${map_run}map" "${kind[@]}")")
  for budget in "${budgets[@]}"; do
    budget_set=()
    [[ ${budget} != - ]] && budget_set=(--set "loop.policy.verification.max_registrations_from_yaw=${budget}")
    for session in 01 02; do
      run=$(replay --sequence "${session}" --map "${map_run}map" --relocalize "${chosen[@]}" \
        "${budget_set[@]}")
      rows+=("${session} ${describer}${budget/#/:} ${map_run} ${run}")
    done
  done
done

"${PYTHON}" - "${rows[@]}" <<'PY'
import csv, json, math, sys
def load(run):
    return json.load(open(run + "metrics.json"))
def percentile(values, q):  # the nearest rank, as the replay's own latency summary
    values = sorted(values)
    return values[max(0, min(len(values) - 1, math.ceil(q * len(values)) - 1))]
def before_location(run, at):
    """process() of the scans up to the one that located the session (all when never)."""
    rows = list(csv.DictReader(open(run + "latency.csv")))
    last = at["frame_id"] if at else None
    ms = [float(r["total_ms"]) - float(r["read_ms"]) for r in rows
          if last is None or int(r["frame_id"]) <= last]
    return percentile(ms, 0.5), percentile(ms, 0.95), len(ms)
names = {"01": "01 (another lane)", "02": "02 (reverse, opposite lane)"}
table, cost = [], []
for row in sys.argv[1:]:
    session, describer, map_run, run = row.split()
    describer, budget = describer.split(":")
    if budget != "-":  # registrations before location (0: as the policy's max_registrations)
        describer += f", yaw budget {budget if budget != '0' else 'off'}"
    a, m = load(map_run), load(run)
    r, g = m["relocalization"], m["pose_graph"]
    at = r.get("located_at")
    located = (f"{at['distance_driven_m']:.0f} m (frame {at['frame_id']}, "
               f"{'right' if at['correct'] else 'WRONG'})") if at else "never"
    in_map = g["optimized"].get("ate_in_map_frame_m")
    table.append(
        f"| {names[session]} | {describer} | {m['threshold']:.4f} | {located} | "
        f"{r['scans_with_map_place']} / {r['scans']} | {r['correctly_relocalized']} "
        f"({100 * r['share_correct_of_scans_with_map_place']:.1f} %) | "
        f"{r['false_relocalizations']} | {g['closures_to_loaded_map']} / {g['closures']} | "
        f"{g['wrong_closures']} | {g['odometry']['ate_aligned_m']:.2f} | "
        f"{g['optimized']['ate_aligned_m']:.2f} | "
        f"{'-' if in_map is None else f'{in_map:.2f}'} | "
        f"{a['pose_graph']['optimized']['ate_aligned_m']:.2f} |")
    lt = m["latency"]["total"]
    p50, p95, scans = before_location(run, at)
    cost.append(f"| {names[session]} | {describer} | {p50:.1f} / {p95:.1f} ({scans}) | "
                f"{lt['p50_ms']:.1f} / {lt['p95_ms']:.1f} / "
                f"{lt['max_ms']:.1f} | {m['scans_per_second']:.1f} |")
print("| session | describer | threshold | located after (frame, right?) | scans with a map place "
      "within 5 m | correctly relocalised (of those) | false relocalisations | closures to the map "
      "/ all | wrong closures | odometry ATE aligned [m] | merged ATE aligned [m] | merged ATE in "
      "the map's frame [m] | map session's optimised ATE [m] |")
print("|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
print("\n".join(table))
print()
print("| session | describer | process() before location p50 / p95 [ms] (scans) | per scan "
      "(verification inside) p50 / p95 / max [ms] | scans/s |")
print("|---|---|---:|---:|---:|")
print("\n".join(cost))
PY
