#!/usr/bin/env bash
# The installed package cannot silently break: installs the build into a temporary prefix,
# builds examples/loop_closure against it with find_package(lidarpr), and runs it on a tiny
# simulated KITTI sequence (HDL-64E, two laps) with the tiny random-init backbone: once with
# the recognizer built in code, once from a YAML config of the same settings (the same
# closures).
# Usage: install_example.sh <build dir> <python with torch>
set -euo pipefail
build=$(cd "$1" && pwd)
python=$2
source_dir=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/lidarpr-install-XXXXXX")
trap 'rm -rf "${work}"' EXIT

# shellcheck source=../support/require_torch.sh
source "${source_dir}/tests/support/require_torch.sh"
require_torch "${python}"

cmake --install "${build}" --prefix "${work}/prefix" >"${work}/install.log"
echo "installed: $(find "${work}/prefix" -type f | wc -l) files"

# The Python package lands where Debian's python3 looks under a prefix (for /usr/local it
# is on sys.path with no variable); it must import from there, away from the build tree.
if [[ -f "${build}/python/lidarpr/__init__.py" ]]; then
  site=$(find "${work}/prefix/lib" -maxdepth 3 -type d -name dist-packages | head -n 1)
  [[ -n "${site}" && -f "${site}/lidarpr/__init__.pyi" ]] ||
    { echo "the lidarpr Python package was not installed under ${work}/prefix/lib"; exit 1; }
  (cd "${work}" && PYTHONPATH="${site}" "${python}" -c \
    "import lidarpr, pathlib; assert pathlib.Path(lidarpr.__file__).is_relative_to('${site}'); print('python package:', lidarpr.__version__, lidarpr.__file__)")
fi
cmake -S "${source_dir}/examples/loop_closure" -B "${work}/example" \
  -DCMAKE_PREFIX_PATH="${work}/prefix" -DCMAKE_BUILD_TYPE=Release >"${work}/configure.log" ||
  { cat "${work}/configure.log"; exit 1; }
cmake --build "${work}/example" -j 2 >"${work}/build.log" || { cat "${work}/build.log"; exit 1; }

"${python}" "${source_dir}/scripts/export_dinov3.py" --random-init --preset tiny --seed 1 \
  -o "${work}/tiny.pt" >/dev/null
cat >"${work}/sim.yaml" <<YAML
output: {root: "${work}/runs", progress: "off"}
simulation:
  format: kitti
  root: "${work}/kitti"
  sensor: hdl64e
  threads: 2
  trajectory: {shape: loop, length: 75, laps: 2, frame_distance: 5.0}
  sessions: [{name: "00"}]
YAML
"${work}/prefix/bin/lidarpr" simulate "${work}/sim.yaml" >/dev/null 2>&1
sequence="${work}/kitti/sequences/00"
cp "${work}/kitti/poses/00.txt" "${sequence}/poses.txt"
"${work}/example/loop_closure" "${work}/tiny.pt" "${sequence}" 0.05 | tee "${work}/out.txt"
grep -q "30 scans, map of 30 places" "${work}/out.txt"
closures=$(grep -c "^loop closure: " "${work}/out.txt" || true)
echo "${closures} loop closures"
[[ ${closures} -gt 0 ]]

# The same recognizer from a config (recognizer_factory): model, policy and sensor as above.
cat >"${work}/loop.yaml" <<YAML
dataset: {format: kitti, root: "${work}/kitti", sequences: ["00"], sensor: {model: hdl64e}}
model: {backbone: "${work}/tiny.pt", device: cpu, head: {type: mean_std}}
loop:
  policy:
    threshold: 0.05
    exclude_recent_s: 3.0
    verification: {method: fast_gicp}
YAML
"${work}/example/loop_closure" --config "${work}/loop.yaml" "${sequence}" | tee "${work}/out_config.txt"
grep -q "30 scans, map of 30 places" "${work}/out_config.txt"
# The closures, scan pairs and measured poses, without the time each took to decide.
closures_of() { grep "^loop closure: " "$1" | sed 's/, decided after.*//' | sort; }
diff <(closures_of "${work}/out.txt") <(closures_of "${work}/out_config.txt") ||
  { echo "the recognizer from the config closed other loops than the one built in code"; exit 1; }
echo "from the config: the same ${closures} loop closures"
