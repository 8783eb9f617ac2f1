#!/usr/bin/env bash
# Re-ranking of the place model by its image's layout (docs/benchmarks.md, "Column-shift
# re-ranking and yaw"): the column shift of range and polar images, the rotation of BEV ones;
# on the quickstart's held-out pairs (queries 01 against databases 03, reversed, and 05, the
# same way), Recall@1 of the BEV, range and polar models (random backbone, pretrained untrained,
# LoRA-trained) without and with `rerank.enabled`, beside Scan Context. Needs a finished
# quickstart (bash scripts/quickstart.sh): its caches, checkpoints and banks are reused.
#   bash scripts/column_rerank_benchmark.sh [-- extra --set overrides, e.g. rerank.candidates=20]
set -euo pipefail
cd "$(dirname "$0")/.."
LIDARPR=${LIDARPR:-./build/lidarpr}
PYTHON=${LIDARPR_PYTHON:-/usr/bin/python3}
CONFIG=configs/quickstart.yaml
export LIDARPR_QUICKSTART=${LIDARPR_QUICKSTART:-data/quickstart}
export LIDARPR_OUTPUTS=${LIDARPR_OUTPUTS:-outputs}
[[ $# -gt 0 && "$1" == "--" ]] && shift
SETS=("$@")
banks="${LIDARPR_QUICKSTART}/banks"
[[ -d "${banks}/scan_context" ]] || { echo "run bash scripts/quickstart.sh first" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "${work}"' EXIT

recall() {  # bank folder of the queries, of the database -> Recall@1
  "${LIDARPR}" eval "${CONFIG}" --set eval.regime=inter --set eval.plots=false \
    --bank "$1" --database-bank "$2" | grep -o 'R@1 [0-9.]*' | head -n 1 | cut -d' ' -f2
}

echo "| projection | backbone | 01 vs 03 (reversed): without | with | 01 vs 05 (same way): without | with |"
echo "|---|---|---:|---:|---:|---:|"
for projection in bev polar range; do
  run=$(ls -td "${LIDARPR_OUTPUTS}/quickstart_train_${projection}"/*/ | head -n 1)
  for head in random untrained trained; do
    chosen=()
    [[ ${head} == random ]] && chosen=(--set "model.backbone=${LIDARPR_QUICKSTART}/dinov3_tiny.pt")
    [[ ${head} == trained ]] && chosen=(--checkpoint "${run}checkpoints/best")
    sequences=(01 03 05)
    # As the quickstart: an untrained head's description starts from session 00.
    [[ ${head} != trained ]] && sequences=(00 01 03 05)
    out="${work}/${head}_${projection}"
    "${LIDARPR}" export "${CONFIG}" --projection "${projection}" --sequence "${sequences[@]}" \
      "${chosen[@]}" --set rerank.enabled=true "${SETS[@]}" --out "${out}" >/dev/null
    plain="${banks}/${head}_${projection}"
    echo "| ${projection} | ${head} | $(recall "${plain}/01" "${plain}/03") | $(recall "${out}/01" "${out}/03") |" \
      "$(recall "${plain}/01" "${plain}/05") | $(recall "${out}/01" "${out}/05") |"
  done
done
sc="${banks}/scan_context"
echo "| Scan Context | (training-free) | $(recall "${sc}/01" "${sc}/03") | | $(recall "${sc}/01" "${sc}/05") | |"
