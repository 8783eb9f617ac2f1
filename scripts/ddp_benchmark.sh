#!/usr/bin/env bash
# Data-parallel training throughput on this machine: one epoch of the quickstart's training
# (sessions 00 + 03, validation on 04, tiny backbone) in one process with one thread, then
# in two Gloo workers with one thread each (`lidarpr train --nproc-per-node 2`). Prints the
# epoch lines: tuples/s and, for the workers, the share of step time in the all-reduces.
# Needs the quickstart's world, caches and backbone (bash scripts/quickstart.sh, once).
# Usage: bash scripts/ddp_benchmark.sh [projection] [--set key=value ...]
set -euo pipefail
cd "$(dirname "$0")/.."
LIDARPR=${LIDARPR:-./build/lidarpr}
export LIDARPR_QUICKSTART=${LIDARPR_QUICKSTART:-data/quickstart}
projection=${1:-range}
shift || true
[[ -f ${LIDARPR_QUICKSTART}/dinov3_tiny.pt ]] ||
  { echo "ddp_benchmark.sh: no quickstart data in ${LIDARPR_QUICKSTART}: run scripts/quickstart.sh first" >&2; exit 1; }
common=(configs/quickstart.yaml --set train.epochs=1 --set "train.data.projection=${projection}"
        --set output.progress=off --set train.validation.every=1000 "$@")
echo "== 1 process, 1 thread"
OMP_NUM_THREADS=1 "${LIDARPR}" train "${common[@]}" --set experiment=ddp_benchmark_1 2>&1 |
  grep -E "epoch 1/1"
echo "== 2 Gloo workers, 1 thread each"
OMP_NUM_THREADS=1 "${LIDARPR}" train "${common[@]}" --set experiment=ddp_benchmark_2 \
  --nproc-per-node 2 2>&1 | grep -E "epoch 1/1"
