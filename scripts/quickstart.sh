#!/usr/bin/env bash
# The README's main command: installs dependencies, builds, then runs the whole pipeline on
# simulated data (configs/quickstart.yaml): tiny random-init DINOv3-architecture backbone,
# simulated KITTI-format sessions, projection caches, brief training per projection, and
# an evaluation of untrained beside trained models and the Scan Context baseline under both
# protocols.
# LIDARPR_SKIP_BUILD=1 reuses an existing ./build (e.g. in tests or after a first run);
# arguments are extra `--set key=value` overrides for every step (the ctest runs a
# miniature this way); LIDARPR_QUICKSTART / LIDARPR_OUTPUTS move the data and run folders.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ ${LIDARPR_SKIP_BUILD:-0} != 1 ]]; then
  bash scripts/install_deps.sh
  bash scripts/build.sh
fi
LIDARPR=${LIDARPR:-./build/lidarpr}
PYTHON=${LIDARPR_PYTHON:-/usr/bin/python3}
CONFIG=${QUICKSTART_CONFIG:-configs/quickstart.yaml}
EVAL_CONFIG=${QUICKSTART_EVAL_CONFIG:-configs/quickstart_eval.yaml}
export LIDARPR_QUICKSTART=${LIDARPR_QUICKSTART:-data/quickstart}
export LIDARPR_OUTPUTS=${LIDARPR_OUTPUTS:-outputs}
WORK=${LIDARPR_QUICKSTART}
SETS=("$@")   # extra --set overrides, applied to every step
started=${SECONDS}

"${LIDARPR}" --version
echo "== 1/5 tiny random-init DINOv3 backbone (no weights are downloaded)"
mkdir -p "${WORK}"
"${PYTHON}" scripts/export_dinov3.py --random-init --preset tiny --seed 1024 \
  --output "${WORK}/dinov3_tiny.pt"
echo "== 2/5 simulated KITTI-format sessions: 00 and 03 (training), 04 (validation), 01 and 02 (held out)"
"${LIDARPR}" simulate "${CONFIG}" "${SETS[@]}"
echo "== 3/5 projection-tensor caches (bev, polar, range, front)"
"${LIDARPR}" cache build "${CONFIG}" "${SETS[@]}"
echo "== 4/5 per projection: untrained descriptors, brief training, trained descriptors"
for projection in bev polar range front; do
  rm -rf "${WORK}/banks/untrained_${projection}" "${WORK}/banks/trained_${projection}"
  # Listing 00 first makes the untrained head's k-means run on a training session, as the
  # trained model's does (on frames of 00 and 03): the two differ only by training.
  "${LIDARPR}" export "${CONFIG}" "${SETS[@]}" --projection "${projection}" --sequence 00 01 02 \
    --out "${WORK}/banks/untrained_${projection}"
  experiment=quickstart_train_${projection}
  "${LIDARPR}" train "${CONFIG}" "${SETS[@]}" --set "experiment=${experiment}" \
    --set "train.data.projection=${projection}"
  run=$(ls -td "${LIDARPR_OUTPUTS}/${experiment}"/*/ | head -n 1)
  "${LIDARPR}" export "${CONFIG}" "${SETS[@]}" --projection "${projection}" --sequence 01 02 \
    --checkpoint "${run}checkpoints/best" --out "${WORK}/banks/trained_${projection}"
done
# The training-free Scan Context baseline on the same held-out frames.
rm -rf "${WORK}/banks/scan_context"
"${LIDARPR}" export "${CONFIG}" "${SETS[@]}" --set describer=scan_context --sequence 01 02 \
  --out "${WORK}/banks/scan_context"
echo "== 5/5 evaluation, queries 02 against database 01: untrained, trained and Scan Context, both protocols"
"${LIDARPR}" eval-batch "${EVAL_CONFIG}" "${SETS[@]}"
echo "quickstart finished in $((SECONDS - started)) s; results in $(ls -td "${LIDARPR_OUTPUTS}"/quickstart_eval/*/ | head -n 1)"
