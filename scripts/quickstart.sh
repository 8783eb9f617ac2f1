#!/usr/bin/env bash
# The README's main command: installs dependencies, builds, then runs the whole pipeline on
# simulated data (configs/quickstart.yaml): a tiny DINOv3-architecture backbone pretrained
# on two other simulated worlds (configs/quickstart_pretrain.yaml, a stand-in for DINOv3's
# weights), simulated KITTI-format sessions, projection caches, brief LoRA training per
# projection, and an evaluation of the random backbone, the pretrained one before and
# after LoRA training and the Scan Context baseline under both protocols.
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
PRETRAIN_CONFIG=${QUICKSTART_PRETRAIN_CONFIG:-configs/quickstart_pretrain.yaml}
export LIDARPR_QUICKSTART=${LIDARPR_QUICKSTART:-data/quickstart}
export LIDARPR_OUTPUTS=${LIDARPR_OUTPUTS:-outputs}
WORK=${LIDARPR_QUICKSTART}
SETS=("$@")   # extra --set overrides, applied to every step
started=${SECONDS}

"${LIDARPR}" --version
echo "== 1/6 tiny random-init DINOv3-architecture backbone (no weights are downloaded)"
mkdir -p "${WORK}"
"${PYTHON}" scripts/export_dinov3.py --random-init --preset tiny --seed 1024 \
  --output "${WORK}/dinov3_tiny.pt"
echo "== 2/6 stand-in for pretrained weights: every weight of it trained on two other worlds (reused while its inputs are unchanged)"
"${LIDARPR}" pretrain "${PRETRAIN_CONFIG}" "${SETS[@]}"
echo "== 3/6 the evaluation world: sessions 00 and 02 (training), 04 (validation), 01, 03 and 05 (held out)"
"${LIDARPR}" simulate "${CONFIG}" "${SETS[@]}"
echo "== 4/6 projection-tensor caches (bev, polar, range, front)"
"${LIDARPR}" cache build "${CONFIG}" "${SETS[@]}"
echo "== 5/6 per projection: random and pretrained backbones untrained, LoRA training, trained descriptors"
for projection in bev polar range front; do
  rm -rf "${WORK}/banks/random_${projection}" "${WORK}/banks/untrained_${projection}" \
    "${WORK}/banks/trained_${projection}"
  # Listing 00 first makes an untrained head's k-means run on a training session, as the
  # trained model's does (on frames of 00 and 02): the two differ only by training.
  "${LIDARPR}" export "${CONFIG}" "${SETS[@]}" --set "model.backbone=${WORK}/dinov3_tiny.pt" \
    --projection "${projection}" --sequence 00 01 03 05 --out "${WORK}/banks/random_${projection}"
  "${LIDARPR}" export "${CONFIG}" "${SETS[@]}" --projection "${projection}" --sequence 00 01 03 05 \
    --out "${WORK}/banks/untrained_${projection}"
  experiment=quickstart_train_${projection}
  # The front view looks one way: its positives must face the anchor's way (00 and 02 drive
  # opposite ways, so across them it would learn pairs that share no scene).
  facing=()
  [[ ${projection} == front ]] && facing=(--set train.tuples.max_heading_difference_deg=45)
  "${LIDARPR}" train "${CONFIG}" "${SETS[@]}" --set "experiment=${experiment}" \
    --set "train.data.projection=${projection}" "${facing[@]}"
  run=$(ls -td "${LIDARPR_OUTPUTS}/${experiment}"/*/ | head -n 1)
  "${LIDARPR}" export "${CONFIG}" "${SETS[@]}" --projection "${projection}" --sequence 01 03 05 \
    --checkpoint "${run}checkpoints/best" --out "${WORK}/banks/trained_${projection}"
done
# The training-free Scan Context baseline on the same held-out frames.
rm -rf "${WORK}/banks/scan_context"
"${LIDARPR}" export "${CONFIG}" "${SETS[@]}" --set describer=scan_context --sequence 01 03 05 \
  --out "${WORK}/banks/scan_context"
echo "== 6/6 evaluation, queries 01 against databases 03 (reverse) and 05 (the same way): random, pretrained, LoRA-trained and Scan Context, both protocols"
"${LIDARPR}" eval-batch "${EVAL_CONFIG}" "${SETS[@]}"
echo "quickstart finished in $((SECONDS - started)) s; results in $(ls -td "${LIDARPR_OUTPUTS}"/quickstart_eval/*/ | head -n 1)"
