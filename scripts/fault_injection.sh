#!/usr/bin/env bash
# Kills lidarpr (kill -9, or SIGINT) in the middle of cache build, train, export and eval of
# a tiny simulated experiment, then checks that nothing is corrupt or half-visible and that
# the next command resumes or redoes the work. One line per scenario, then a summary; exit 1
# when a scenario fails. Needs a built ./build (or $LIDARPR) and /usr/bin/python3 with torch.
#   bash scripts/fault_injection.sh
set -uo pipefail
cd "$(dirname "$0")/.."
LIDARPR=$(realpath "${LIDARPR:-./build/lidarpr}")
PYTHON=${LIDARPR_PYTHON:-/usr/bin/python3}
WORK=$(mktemp -d "${TMPDIR:-/tmp}/lidarpr-faults-XXXXXX")
trap 'rm -rf "${WORK}"' EXIT
passed=0
failed=0

report() {  # report <ok 0|1> <scenario> <detail>
  if [[ $1 == 0 ]]; then
    passed=$((passed + 1))
    printf 'ok    %-44s %s\n' "$2" "$3"
  else
    failed=$((failed + 1))
    printf 'FAIL  %-44s %s\n' "$2" "$3"
  fi
}

# Starts `lidarpr $@` in the background, sends `signal` after `delay` seconds, waits; prints
# the exit status.
interrupt_after() {
  local delay=$1 signal=$2
  shift 2
  "${LIDARPR}" "$@" >"${WORK}/last.out" 2>&1 &
  local pid=$!
  sleep "${delay}"
  kill "-${signal}" "${pid}" 2>/dev/null
  wait "${pid}"
  echo $?
}

"${PYTHON}" scripts/export_dinov3.py --random-init --preset tiny --seed 1 -o "${WORK}/tiny.pt" \
  >/dev/null || { echo "fault_injection.sh: cannot export the tiny backbone"; exit 1; }
CONFIG=${WORK}/faults.yaml
cat >"${CONFIG}" <<EOF
experiment: faults
seed: 7
output: {root: "${WORK}/runs", progress: "off"}
simulation:
  format: kitti
  root: "${WORK}/kitti"
  sensor: vlp16
  threads: 2
  trajectory: {shape: loop, length: 150, laps: 2, frame_distance: 2.5}
  sessions: [{name: "00"}, {name: "01", lateral_offset: 3.5, change: 0.3}]
dataset: {format: kitti, root: "${WORK}/kitti", sequences: ["00", "01"], sensor: {model: vlp16}}
projection:
  bev: {height: 64, width: 64}
  polar: {height: 64, width: 64}
  range: {height: 16, width: 256, native_width: 256}
  front: {height: 16, width: 128, native_width: 128}
cache: {root: "${WORK}/cache", threads: 2}
model:
  backbone: "${WORK}/tiny.pt"
  device: cpu
  batch_size: 8
  lora: {rank: 4, alpha: 8, dropout: 0.0}
  head: {type: netvlad, netvlad: {clusters: 4, kmeans_samples_per_image: 8}}
train:
  epochs: 30
  batch_tuples: 4
  head_init_frames: 16
  tuples: {negatives: 3}
  validation: {fraction: 0.3, exclude_frames: 5}
  data: {sequences: ["00"], projection: range, frames: 0}
eval: {regime: inter, batch_size: 8, pr_points: 50}
EOF
"${LIDARPR}" simulate "${CONFIG}" >/dev/null 2>&1 || { echo "fault_injection.sh: simulate failed"; exit 1; }

# --- cache build --------------------------------------------------------------------------
for delay in 0.3 0.8 1.5; do
  rm -rf "${WORK}/cache"
  status=$(interrupt_after "${delay}" KILL cache build "${CONFIG}")
  "${LIDARPR}" cache verify "${CONFIG}" >"${WORK}/verify.out" 2>&1
  verify=$?
  "${LIDARPR}" cache build "${CONFIG}" >/dev/null 2>&1
  rebuild=$?
  "${LIDARPR}" cache verify "${CONFIG}" >/dev/null 2>&1
  after=$?
  ok=$([[ ${verify} -le 1 && ${rebuild} == 0 && ${after} == 0 ]] && echo 0 || echo 1)
  report "${ok}" "cache build, kill -9 after ${delay} s" \
    "exit ${status}; verify ${verify}, rebuild ${rebuild}, verify after ${after}"
done

# --- train --------------------------------------------------------------------------------
latest_run() { ls -td "${WORK}/runs/faults"/*/ 2>/dev/null | head -n 1; }
for delay in 2 5 9; do
  rm -rf "${WORK}/runs"
  status=$(interrupt_after "${delay}" KILL train "${CONFIG}")
  run=$(latest_run)
  log_lines=$(wc -l <"${run}log.txt" 2>/dev/null || echo 0)
  if [[ -L "${run}checkpoints/last" ]]; then
    "${LIDARPR}" train --resume "${run}" >"${WORK}/resume.out" 2>&1
    resumed=$?
    what="resumed from its checkpoint: exit ${resumed}"
  else
    # Killed before the first checkpoint: nothing to resume, a fresh run starts over.
    "${LIDARPR}" train --resume "${run}" >"${WORK}/resume.out" 2>&1
    nothing=$?
    grep -q "nothing to resume" "${WORK}/resume.out" && [[ ${nothing} == 1 ]]
    resumed=$?
    what="no checkpoint yet: --resume says so (exit ${nothing})"
  fi
  leftovers=$(find "${run}checkpoints" -maxdepth 1 -name '.tmp-*' 2>/dev/null | wc -l)
  ok=$([[ ${resumed} == 0 && ${log_lines} -gt 0 ]] && echo 0 || echo 1)
  report "${ok}" "train, kill -9 after ${delay} s" \
    "exit ${status}; log.txt ${log_lines} lines; ${what}; ${leftovers} temporary folders"
done
rm -rf "${WORK}/runs"
status=$(interrupt_after 5 INT train "${CONFIG}")
run=$(latest_run)
"${LIDARPR}" train --resume "${run}" >/dev/null 2>&1
resumed=$?
ok=$([[ ${status} == 130 && -L "${run}checkpoints/last" && ${resumed} == 0 ]] && echo 0 || echo 1)
report "${ok}" "train, SIGINT after 5 s" "exit ${status} (130 expected), checkpoint saved; resume ${resumed}"
checkpoint="${run}checkpoints/last"

# --- export and eval ----------------------------------------------------------------------
BANKS=${WORK}/banks
for delay in 1 1.5 2; do
  rm -rf "${BANKS}"
  status=$(interrupt_after "${delay}" KILL export "${CONFIG}" --checkpoint "${checkpoint}" \
    --sequence 00 01 --projection range --out "${BANKS}")
  visible=""
  for sequence in 00 01; do
    state=absent
    if [[ -e "${BANKS}/${sequence}" ]]; then
      # A bank that reads and evaluates is whole (the map regime takes one bank alone).
      "${LIDARPR}" eval "${CONFIG}" --bank "${BANKS}/${sequence}" --set eval.regime=map --set eval.map.exclude_seconds=2 \
        >"${WORK}/eval.out" 2>&1 && state=complete || state="HALF-WRITTEN ($(tail -1 "${WORK}/eval.out"))"
    fi
    visible="${visible}${sequence} ${state}, "
  done
  "${LIDARPR}" export "${CONFIG}" --checkpoint "${checkpoint}" --sequence 00 01 --projection range \
    --out "${BANKS}" >/dev/null 2>&1
  again=$?
  ok=$([[ ${visible} != *HALF-WRITTEN* && ${again} == 0 ]] && echo 0 || echo 1)
  report "${ok}" "export, kill -9 after ${delay} s" "exit ${status}; banks ${visible}export again ${again}"
done
status=$(interrupt_after 0.5 KILL eval "${CONFIG}" --bank "${BANKS}/01" --set eval.regime=map --set eval.map.exclude_seconds=2)
half=0
for metrics in $(find "${WORK}/runs" -name metrics.json); do
  "${PYTHON}" -c "import json,sys; json.load(open(sys.argv[1]))" "${metrics}" 2>/dev/null || half=1
done
report "${half}" "eval, kill -9 after 0.5 s" "exit ${status}; every metrics.json parses"

echo "${passed} scenarios survived, ${failed} failed"
[[ ${failed} == 0 ]]
