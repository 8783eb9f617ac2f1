#!/usr/bin/env bash
# The trainer's learning check for one projection: Recall@1 of the untrained model, of the
# trained run's `best` and of its `last` checkpoint, on held-out sessions (inter-sequence:
# queries against a database session), with the same config and overrides for all three.
#
#   bash scripts/learning_check.sh <config> <projection> <queries> <database> <kmeans> [--set k=v ...]
#   e.g. bash scripts/learning_check.sh configs/learning_check.yaml range 01 03 00
#        bash scripts/learning_check.sh configs/quickstart.yaml range 02 01 00 \
#          --set train.optimizer.lora.lr=1e-4
#
# <kmeans>: a training sequence, listed first in the exports so that an untrained NetVLAD
# takes its k-means clusters from training frames, as the trained model's head did.
#
# Needs the config's caches (lidarpr cache build) and backbone; trains a new run under
# <output.root>/learning_check_<projection>/ and writes banks under a temporary folder.
# Prints one line per model. Used for the sweeps in docs/benchmarks.md (section train).
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ $# -lt 5 ]]; then
  echo "usage: $0 <config> <projection> <queries> <database> <kmeans sequence> [--set key=value ...]" >&2
  exit 2
fi
config=$1 projection=$2 queries=$3 database=$4 kmeans=$5
shift 5
LIDARPR=${LIDARPR:-./build/lidarpr}
banks=$(mktemp -d "${TMPDIR:-/tmp}/lidarpr-learning-check-XXXXXX")
trap 'rm -rf "${banks}"' EXIT
experiment=learning_check_${projection}
sets=(--set "train.data.projection=${projection}" "$@")
"${LIDARPR}" train "${config}" --set "experiment=${experiment}" "${sets[@]}" --set output.progress=off \
  > "${banks}/train.log" 2>&1 || { tail -n 20 "${banks}/train.log"; exit 1; }
run=$(grep -o "checkpoints: [^ ]*" "${banks}/train.log" | head -n 1 | sed 's/checkpoints: //; s|/checkpoints/.*||')
[[ -d ${run} ]] || { echo "no run folder found in the training log" >&2; tail -n 5 "${banks}/train.log"; exit 1; }
for model in untrained best last; do
  checkpoint=()
  [[ ${model} == untrained ]] || checkpoint=(--checkpoint "${run}/checkpoints/${model}")
  "${LIDARPR}" export "${config}" "${sets[@]}" --set output.progress=off --projection "${projection}" \
    --sequence "${kmeans}" "${database}" "${queries}" "${checkpoint[@]}" --out "${banks}/${model}" > "${banks}/export.log" 2>&1 ||
    { tail -n 20 "${banks}/export.log"; exit 1; }
  line=$("${LIDARPR}" eval "${config}" "${sets[@]}" --set eval.regime=inter --set output.progress=off \
           --bank "${banks}/${model}/${queries}" --database-bank "${banks}/${model}/${database}" 2>&1 |
         grep "R@1" | head -n 1)
  echo "${projection} ${model}: ${line}"
done
echo "validation Recall@1 per epoch ($(basename "${run}")): $(cut -d, -f6 "${run}/epochs.csv" | tail -n +2 | tr '\n' ' ')"
