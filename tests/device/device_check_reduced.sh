#!/usr/bin/env bash
# DeviceCheck.ReducedOnCpu: scripts/device_check.sh end to end at toy sizes against this build
# (no rebuild, no tests: ctest runs those itself), then checks its JSON: every descriptor case
# measured, the training step's figures in range, and the FLOPs of a step against the
# formula written out here from the tiny preset's dimensions in scripts/export_dinov3.py.
#   device_check_reduced.sh <source dir> <build dir> <python with torch>
set -euo pipefail
source_dir="$1" build_dir="$2" python="$3"
if ! "${python}" -c "import torch" 2>/dev/null; then
  echo "SKIPPED: ${python} has no torch (the export script needs it)"
  exit 0
fi
out="$(mktemp -d)"
trap 'rm -rf "${out}"' EXIT
bash "${source_dir}/scripts/device_check.sh" --reduced --no-build --no-tests \
    --build-dir "${build_dir}" --out "${out}"
"${python}" - "${out}/device_check.json" "${source_dir}/scripts" <<'PY'
import json, sys
sys.path.insert(0, sys.argv[2])
from export_dinov3 import PRESETS, PATCH_SIZE, STORAGE_TOKENS

report = json.load(open(sys.argv[1]))
cases = report["describe"]["describe"]
assert [(c["precision"], c["height"], c["width"], c["batch"]) for c in cases] == [
    ("fp32", 64, 64, 1), ("fp32", 64, 64, 4)], cases
assert all(c["images_per_s"] > 0 and c["passes"] >= 3 for c in cases), cases
train = report["train_step"]
assert train["images_per_step"] == 2 * (2 + 2), train
assert train["steps_measured"] >= 1 and train["step_s_median"] > 0, train
assert 0.0 <= train["data_wait_share"] <= 1.0, train
# Forward FLOPs of one 64x64 image through the tiny ViT, from its definition.
dim, depth, heads, hidden = PRESETS["tiny"]
patches = (64 // PATCH_SIZE) ** 2
tokens = patches + 1 + STORAGE_TOKENS
per_block = 2 * tokens * (3 * dim * dim + dim * dim + 2 * dim * hidden) + 4 * tokens * tokens * dim
expected = depth * per_block + 2 * patches * 3 * PATCH_SIZE * PATCH_SIZE * dim
assert train["tokens_per_image"] == tokens, train
assert train["forward_flops_per_image"] == expected, (train["forward_flops_per_image"], expected)
assert train["step_flops"] == 2 * expected * train["images_per_step"], train
assert "mfu" not in train, train
assert train["world_size"] == 1 and 0.0 <= train["all_reduce_share"] < 1.0, train
skipped = " | ".join(report["skipped"])
assert "CUDA" in skipped and "bf16" in skipped and "MFU" in skipped, skipped
print("device check JSON ok:", json.dumps(train))
PY
