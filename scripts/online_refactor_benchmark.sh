#!/usr/bin/env bash
# Before / after of a change to the online side (issue 42's rule: neither may get slower
# beyond noise; docs/benchmarks.md): for each build folder given, in turn within each of
# ROUNDS rounds so that both see the same load,
# - PlaceRecognizer::process on the 34 real KITTI 00 scans (recognition_bench
#   BM_ProcessKittiScanTiny: 340 scans, one torch thread): p50 and p95 [ms];
# - the import time of `lidarpr` and then of its online module (`lidarpr._online`, which
#   loads LibTorch), each in a fresh interpreter, median of IMPORTS [ms].
# Prints a Markdown table: per build, the median over the rounds of each figure, and the
# range over the rounds in brackets.
#   ROUNDS=3 IMPORTS=15 bash scripts/online_refactor_benchmark.sh BUILD_BEFORE BUILD_AFTER
# Each build needs benchmarks/recognition_bench (-DLIDARPR_BUILD_BENCHMARKS=ON) and python/.
set -euo pipefail
ROUNDS=${ROUNDS:-3}
IMPORTS=${IMPORTS:-15}
PYTHON=${LIDARPR_PYTHON:-/usr/bin/python3}
[[ $# -ge 1 ]] || { echo "usage: $0 BUILD_DIR..." >&2; exit 2; }
for build in "$@"; do
  [[ -x "${build}/benchmarks/recognition_bench" ]] ||
    { echo "${build}/benchmarks/recognition_bench: not built (LIDARPR_BUILD_BENCHMARKS=ON)" >&2; exit 1; }
  [[ -f "${build}/python/lidarpr/__init__.py" ]] ||
    { echo "${build}/python: no lidarpr package built" >&2; exit 1; }
done
results=$(mktemp)
trap 'rm -f "${results}" "${results}.json"' EXIT

import_ms() {  # build, statement timed after `import lidarpr` (or none)
  PYTHONPATH="$1/python" "${PYTHON}" - "$2" "${IMPORTS}" <<'PY'
import statistics, subprocess, sys
statement, runs = sys.argv[1], int(sys.argv[2])
code = ("import time\n" + ("import lidarpr\n" if statement != "import lidarpr" else "") +
        "t = time.perf_counter()\n" + statement + "\nprint((time.perf_counter() - t) * 1e3)")
print(statistics.median(float(subprocess.check_output([sys.executable, "-c", code]))
                        for _ in range(runs)))
PY
}

for round in $(seq "${ROUNDS}"); do
  for build in "$@"; do
    # The model's log lines go to stdout: the figures come through a file.
    "${build}/benchmarks/recognition_bench" --benchmark_filter='BM_ProcessKittiScanTiny(/precision:0)?$' \
      --benchmark_out="${results}.json" --benchmark_out_format=json >/dev/null 2>&1
    read -r p50 p95 < <("${PYTHON}" -c 'import json,sys; b=json.load(open(sys.argv[1]))["benchmarks"][0]; print(b["p50_ms"], b["p95_ms"])' "${results}.json")
    lidarpr=$(import_ms "${build}" "import lidarpr")
    online=$(import_ms "${build}" "import lidarpr._online")
    echo "${build} ${p50} ${p95} ${lidarpr} ${online}" >>"${results}"
    echo "round ${round}: ${build}: process p50 ${p50} ms, p95 ${p95} ms; import lidarpr ${lidarpr} ms, lidarpr._online ${online} ms" >&2
  done
done
"${PYTHON}" - "${results}" "$@" <<'PY'
import statistics, sys
rows = [line.split() for line in open(sys.argv[1])]
print("| build | process() p50 [ms] | process() p95 [ms] | import lidarpr [ms] | import lidarpr._online [ms] |")
print("|---|---:|---:|---:|---:|")
for build in sys.argv[2:]:
    mine = [list(map(float, r[1:])) for r in rows if r[0] == build]
    cells = []
    for column in zip(*mine):
        cells.append(f"{statistics.median(column):.1f} ({min(column):.1f}-{max(column):.1f})")
    print(f"| {build} | " + " | ".join(cells) + " |")
PY
