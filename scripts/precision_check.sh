#!/usr/bin/env bash
# model.precision on the quickstart's trained models (run scripts/quickstart.sh first): the
# LoRA-trained mean+std models of the four projections and the MixVPR models of BEV and
# polar export the held-out sessions 01, 03 and 05 in fp32, bf16 and int8 in one run; each
# bank is evaluated as the quickstart evaluates (queries 01 against 03 and against 05,
# inter-sequence), and each reduced bank is compared frame by frame with the fp32 one
# (cosine of the L2-normalised descriptors). Prints one markdown table: per model, pair and
# precision, R@1, max-F1 (paper and loop_closure protocols), their difference to fp32, and
# the lowest and median cosine; the last line names the largest metric difference.
#   LIDARPR_QUICKSTART=data/quickstart LIDARPR_OUTPUTS=outputs bash scripts/precision_check.sh
set -euo pipefail
cd "$(dirname "$0")/.."
LIDARPR=${LIDARPR:-./build/lidarpr}
PYTHON=${LIDARPR_PYTHON:-/usr/bin/python3}
export LIDARPR_QUICKSTART=${LIDARPR_QUICKSTART:-data/quickstart}
export LIDARPR_OUTPUTS=${LIDARPR_OUTPUTS:-outputs}
BANKS=${LIDARPR_QUICKSTART}/banks_precision
MODELS=(trained_bev trained_polar trained_range trained_front mixvpr_bev mixvpr_polar)
PRECISIONS=(fp32 bf16 int8)
latest_run() { ls -td "${LIDARPR_OUTPUTS}/$1"/*/ | head -n 1; }

for model in "${MODELS[@]}"; do
  head=${model%_*}
  projection=${model#*_}
  config=configs/quickstart.yaml
  experiment=quickstart_train_${projection}
  if [[ ${head} == mixvpr ]]; then
    config=configs/quickstart_heads/mixvpr.yaml
    experiment=quickstart_train_mixvpr_${projection}
  fi
  run=$(latest_run "${experiment}")
  for precision in "${PRECISIONS[@]}"; do
    rm -rf "${BANKS}/${model}_${precision}"
    "${LIDARPR}" export "${config}" --set "train.data.projection=${projection}" \
      --projection "${projection}" --set "model.precision=${precision}" --sequence 01 03 05 \
      --checkpoint "${run}checkpoints/best" --out "${BANKS}/${model}_${precision}" >/dev/null
  done
done

grid=$(mktemp --suffix=.yaml)
trap 'rm -f "${grid}"' EXIT
{
  echo "base: $(pwd)/configs/quickstart.yaml"
  echo "experiment: precision_check"
  echo "eval:"
  echo "  regime: inter"
  echo "  batch_grid:"
  for database in 03 05; do
    echo "    - dataset: quickstart"
    echo "      describers:"
    for model in "${MODELS[@]}"; do
      for precision in "${PRECISIONS[@]}"; do echo "        - {name: ${model}_${precision}}"; done
    done
    echo "      sequences: [\"01\"]"
    echo "      regime: inter"
    echo "      name: \"{describer}_vs_${database}\""
    echo "      bank: \"${BANKS}/{describer}/{sequence}\""
    echo "      database_bank: \"${BANKS}/{describer}/${database}\""
  done
} >"${grid}"
"${LIDARPR}" eval-batch "${grid}" >/dev/null
results=$(latest_run precision_check)

"${PYTHON}" - "${results}summary.csv" "${BANKS}" <<'PY'
import csv, sys
import numpy as np
summary, banks = sys.argv[1], sys.argv[2]
rows = {r["entry"]: r for r in csv.DictReader(open(summary))}
metrics = ["R@1", "max-F1 paper", "max-F1 loop_closure"]
print("| model | pair | precision | R@1 | max-F1 paper | max-F1 loop closure | largest diff to fp32 | cosine min / median |")
print("|---|---|---|---|---|---|---|---|")
worst = (0.0, "")
for model in ["trained_bev", "trained_polar", "trained_range", "trained_front", "mixvpr_bev", "mixvpr_polar"]:
    for database in ["03", "05"]:
        base = rows[f"{model}_fp32_vs_{database}"]
        for precision in ["fp32", "bf16", "int8"]:
            row = rows[f"{model}_{precision}_vs_{database}"]
            diff = max(abs(float(row[m]) - float(base[m])) for m in metrics)
            cosines = []
            for sequence in ["01", database]:
                a = np.load(f"{banks}/{model}_{precision}/{sequence}/descriptors.npy").astype(np.float64)
                b = np.load(f"{banks}/{model}_fp32/{sequence}/descriptors.npy").astype(np.float64)
                cosines.append((a * b).sum(1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1))
            cosine = np.concatenate(cosines)
            if diff > worst[0]:
                worst = (diff, f"{model} 01 vs {database} {precision}")
            print(f"| {model} | 01 vs {database} | {precision} | " +
                  " | ".join(f"{float(row[m]):.3f}" for m in metrics) +
                  f" | {diff:.3f} | {cosine.min():.5f} / {np.median(cosine):.5f} |")
print(f"\nlargest metric difference to fp32: {worst[0]:.3f} ({worst[1] or 'none'})")
PY
