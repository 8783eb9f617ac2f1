#!/usr/bin/env bash
# The GPU check of lidarpr in one command (issue 18): configure and build against the
# machine's LibTorch, run the model / train / describe tests on the device, measure
# descriptor throughput and a training step, and write one JSON.
#
#   bash scripts/device_check.sh [--out DIR] [--build-dir DIR] [--reduced] [--no-build]
#                                [--no-tests] [--bundle] [--jobs N]
#
# On a CUDA machine (a Python whose torch sees a GPU): LibTorch is that torch's
# (torch.utils.cmake_prefix_path); the dependencies come from .cache/device-bundle.tar.xz
# (scripts/device_bundle.sh, carried to the machine) when the system has no yaml-cpp, and the
# build then leaves out PCL and OpenCV. Figures: ViT-B/16 (random init) descriptors/s at
# 256x256 and 96x512, fp32 and bf16 autocast, batch 1 and 32; a training step (LoRA r 16 +
# NetVLAD 64, 6 tuples x 12 images, bf16) on a BEV cache built from simulated scans: step
# time, images/s, peak GPU memory, model FLOPs utilisation, data-loader wait share.
#
# --bundle: use the bundle even where the system has the packages (to try the GPU
# machine's build on a Debian machine). --reduced: the same path at toy sizes (tiny
# backbone, 64x64, a few steps); on this CPU machine it is a ctest entry
# (DeviceCheck.ReducedOnCpu) with --no-build --no-tests against the build being tested.
# Everything left out is listed at the end and in the JSON, with why.
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${OUT:-${repo}/device-check}"
build="${repo}/build-device"
reduced=0
bundle=0
do_build=1
do_tests=1
jobs="$(nproc)"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --build-dir) build="$2"; shift 2 ;;
    --reduced) reduced=1; shift ;;
    --no-build) do_build=0; shift ;;
    --no-tests) do_tests=0; shift ;;
    --bundle) bundle=1; shift ;;
    --jobs) jobs="$2"; shift 2 ;;
    -h | --help) sed -n '2,21p' "$0"; exit 0 ;;
    *) echo "device_check.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
mkdir -p "${out}"
out="$(cd "${out}" && pwd)"
work="${out}/work"
mkdir -p "${work}"
skipped=()
skip() {
  skipped+=("$1")
  echo "device_check.sh: left out: $1"
}
step() { echo "== device_check.sh [$(date -u +%T)] $*"; }
started=${SECONDS}

# --- the machine ------------------------------------------------------------------------
python=""
for candidate in python3 /usr/bin/python3; do
  if command -v "${candidate}" >/dev/null && "${candidate}" -c "import torch" 2>/dev/null; then
    python="$(command -v "${candidate}")"
    break
  fi
done
[[ -n "${python}" ]] || { echo "device_check.sh: no Python with torch (python3, /usr/bin/python3)" >&2; exit 1; }
cuda="$("${python}" -c "import torch; print(int(torch.cuda.is_available()))")"
card=""
device="cpu"
if [[ "${cuda}" == 1 ]]; then
  device="cuda:0"
  card="$(nvidia-smi --query-gpu=name --format=csv,noheader | head -1 || true)"
  step "CUDA: ${card} (torch $("${python}" -c 'import torch; print(torch.__version__)'))"
else
  skip "CUDA: no GPU is visible to ${python}'s torch; everything ran on the CPU"
fi

# --- build ------------------------------------------------------------------------------
if [[ ${do_build} == 1 ]]; then
  cmake_args=(-DCMAKE_BUILD_TYPE=Release -DLIDARPR_BUILD_TESTS=ON -DLIDARPR_BUILD_BENCHMARKS=OFF
              "-DLIDARPR_PYTHON_FOR_TOOLS=${python}")
  command -v ninja >/dev/null && cmake_args+=(-G Ninja)
  if [[ "${cuda}" == 1 ]]; then
    cmake_args+=("-DCMAKE_PREFIX_PATH=$("${python}" -c 'import torch; print(torch.utils.cmake_prefix_path)')")
    # The card's architecture only: no device-code build for others (faster configure).
    arch="$("${python}" -c 'import torch; print("%d.%d" % torch.cuda.get_device_capability(0))')"
    cmake_args+=("-DTORCH_CUDA_ARCH_LIST=${arch}")
  fi
  if [[ ${bundle} == 1 || ! -e /usr/include/yaml-cpp/yaml.h ]]; then
    bundle_archive="${repo}/.cache/device-bundle.tar.xz"
    [[ -f "${bundle_archive}" ]] || {
      echo "device_check.sh: this machine has no yaml-cpp and there is no ${bundle_archive}:" \
           "make it with scripts/device_bundle.sh on a Debian 12 machine and carry it" >&2
      exit 1
    }
    mkdir -p "${build}"
    rm -rf "${build}/device-bundle"
    tar -C "${build}" -xJf "${bundle_archive}"
    if [[ "${cuda}" == 1 ]]; then
      # Gloo's headers must be the ones this LibTorch was built with: its own, or none.
      rm -rf "${build}/device-bundle/include/gloo"
      torch_include="$("${python}" -c 'import os, torch; print(os.path.join(os.path.dirname(torch.__file__), "include"))')"
      if [[ ! -d "${torch_include}/gloo" ]]; then
        cmake_args+=(-DLIDARPR_WITH_GLOO=OFF)
        skip "Gloo: ${torch_include} has no Gloo headers, so the build has NCCL only (the Gloo tests skip)"
      fi
    fi
    cmake_args+=("-DLIDARPR_DEPS_BUNDLE=${build}/device-bundle" -DLIDARPR_WITH_PCL=OFF
                 -DLIDARPR_WITH_OPENCV=OFF -DLIDARPR_WITH_CERES=OFF -DLIDARPR_WITH_ROSBAG=OFF)
    skip "PCL, OpenCV, Ceres and the ROS bag codecs: not on this machine (bundle build): RANSAC ground removal, ICP, PNG plots, the pose graph, dataset.format rosbag"
  fi
  step "configure ${build}"
  cmake -S "${repo}" -B "${build}" "${cmake_args[@]}" >"${out}/configure.log" 2>&1 || {
    tail -40 "${out}/configure.log"; exit 1; }
  step "build (${jobs} jobs)"
  cmake --build "${build}" -j "${jobs}" --target lidarpr test_model test_train test_describe \
      lidarpr_device_bench >"${out}/build.log" 2>&1 || { grep -m20 -B2 -A6 "error" "${out}/build.log" || tail -40 "${out}/build.log"; exit 1; }
  step "built in $((SECONDS - started)) s"
fi
lidarpr="${build}/lidarpr"
bench="${build}/tests/lidarpr_device_bench"
[[ -x "${lidarpr}" && -x "${bench}" ]] || { echo "device_check.sh: ${lidarpr} or ${bench} is missing (build first)" >&2; exit 1; }
"${lidarpr}" --version | tee "${out}/version.txt"

# --- tests on the device ----------------------------------------------------------------
if [[ ${do_tests} == 1 ]]; then
  step "model / train / describe tests with LIDARPR_TEST_DEVICE=${device}"
  if LIDARPR_TEST_DEVICE="${device}" ctest --test-dir "${build}" -L '^(model|train|describe)$' \
      -j "$(( jobs > 1 ? jobs / 2 : 1 ))" --timeout 300 --output-on-failure --output-junit "${out}/tests.xml" >"${out}/tests.log" 2>&1; then
    tail -3 "${out}/tests.log"
  else
    grep -E "tests passed|\*\*\*Failed|Failed  |Exception" "${out}/tests.log" | head -40 || true
    echo "device_check.sh: some tests failed on ${device} (${out}/tests.log); the figures follow"
  fi
else
  skip "tests: --no-tests"
fi

# --- figures ----------------------------------------------------------------------------
if [[ ${reduced} == 1 ]]; then
  preset=tiny sizes=64x64 batches=1,4 seconds=0.3 side=64 rank=4 clusters=8 tuples=2 negatives=2
  length=60 epochs=1
else
  preset=vitb16 sizes=256x256,96x512 batches=1,32 seconds=3 side=256 rank=16 clusters=64
  tuples=6 negatives=10 length=240 epochs=2
fi
backbone="${work}/${preset}.pt"
step "export the ${preset} backbone (random init)"
[[ -f "${backbone}" ]] || "${python}" "${repo}/scripts/export_dinov3.py" --random-init --preset "${preset}" \
    --seed 1024 -o "${backbone}" >"${out}/export.log" 2>&1 || { tail -20 "${out}/export.log"; exit 1; }

step "descriptor throughput (${sizes}; batches ${batches})"
"${bench}" --backbone "${backbone}" --device "${device}" --sizes "${sizes}" --batches "${batches}" \
    --precisions fp32,bf16 --seconds "${seconds}" --clusters "${clusters}" --out "${work}/describe.json"

step "training step on a simulated BEV cache (LoRA r ${rank}, NetVLAD ${clusters}, ${tuples} tuples x $((negatives + 2)) images)"
cat >"${work}/train.yaml" <<EOF
experiment: device_check
seed: 1024
output: {root: "${work}/outputs", progress: "off"}
simulation:
  world: outdoor
  format: kitti
  root: "${work}/kitti"
  sensor: hdl64e
  threads: 0
  trajectory: {shape: loop, length: ${length}, laps: 2, frame_distance: 2.0}
  sessions: [{name: "00"}]
dataset: {format: kitti, root: "${work}/kitti", sequences: ["00"]}
preprocess: {curvature: {k: 16}}
projection:
  bev: {height: ${side}, width: ${side}}
  polar: {enabled: false}
  range: {enabled: false}
  front: {enabled: false}
cache: {root: "${work}/cache", threads: 0}
model:
  backbone: "${backbone}"
  device: "${device}"
  autocast: true
  autocast_dtype: bfloat16
  lora: {rank: ${rank}, alpha: $((2 * rank))}
  head: {type: netvlad, netvlad: {clusters: ${clusters}}}
train:
  epochs: ${epochs}
  batch_tuples: ${tuples}
  autocast: true
  head_init_frames: 16
  tuples: {negatives: ${negatives}, exclude_frames: 5}
  augment: {rotation: false}
  mining: {enabled: false}
  validation: {fraction: 0}
  data: {sequences: ["00"], frames: 0, projection: bev, workers: 4}
EOF
"${lidarpr}" simulate "${work}/train.yaml" >"${out}/simulate.log" 2>&1 || { tail -20 "${out}/simulate.log"; exit 1; }
"${lidarpr}" cache build "${work}/train.yaml" >"${out}/cache.log" 2>&1 || { tail -20 "${out}/cache.log"; exit 1; }
memory_log="${work}/gpu_memory.log"
sampler=""
if [[ "${cuda}" == 1 ]]; then
  nvidia-smi --query-gpu=memory.used --format=csv,noheader,nounits -lms 100 >"${memory_log}" &
  sampler=$!
fi
rm -rf "${work}/outputs"
# A data-parallel group of one (torchrun's variables, NCCL on CUDA, Gloo on the CPU): the
# step then pays for the gradient all-reduce as every rank of a multi-GPU run does, and the
# log gives its share, the baseline for scaling.
port="$("${python}" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
WORLD_SIZE=1 RANK=0 LOCAL_RANK=0 MASTER_ADDR=127.0.0.1 MASTER_PORT="${port}" \
  "${lidarpr}" train "${work}/train.yaml" >"${out}/train.log" 2>&1 || { tail -30 "${out}/train.log"; [[ -n "${sampler}" ]] && kill "${sampler}"; exit 1; }
peak_memory=-1
if [[ -n "${sampler}" ]]; then
  kill "${sampler}" 2>/dev/null || true
  peak_memory="$(sort -n "${memory_log}" | tail -1)"
else
  skip "peak GPU memory: no GPU"
fi
run_dir="$(dirname "$(find "${work}/outputs" -name steps.csv | head -1)")"
report_args=(--describe "${work}/describe.json" --run "${run_dir}" --train-log "${out}/train.log"
             --backbone "${backbone}"
             --height "${side}" --width "${side}" --images-per-step $((tuples * (negatives + 2)))
             --card "${card}" --peak-memory-mib "${peak_memory}" --out "${out}/device_check.json")
for s in "${skipped[@]}"; do report_args+=(--skipped "${s}"); done
"${python}" "${repo}/scripts/device_report.py" "${report_args[@]}"
step "done in $((SECONDS - started)) s: ${out}/device_check.json"
