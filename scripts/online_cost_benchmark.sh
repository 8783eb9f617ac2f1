#!/usr/bin/env bash
# Issue 32's figures in one run on one machine, each beside its reference (docs/benchmarks.md,
# section loop): Scan Context per scan and per pair (best of 5) against the original
# implementation's figures on this machine kind; fast_gicp against PCL's GICP and ICP as the
# recognizer used them, on the 17 real KITTI 00 loop pairs; the exact curvature beside the
# per-point nanoflann search it replaced; the map's search, Flat against HNSW32 and
# IVF1024,Flat, at 10k, 100k and 1M places. Needs a build with benchmarks
# (LIDARPR_BUILD_BENCHMARKS=ON) and ../shared. The 1M maps are built once (HNSW32: about two
# minutes, IVF: seconds) and cached in $LIDARPR_MAP_BENCH_CACHE (default /tmp/lidarpr-map-bench, ~3 GB);
# --no-1m leaves them out.
#   bash scripts/online_cost_benchmark.sh [--no-1m]
set -euo pipefail
cd "$(dirname "$0")/.."
BENCH=${LIDARPR_BENCH_BIN:-build/benchmarks}
PYTHON=${LIDARPR_PYTHON:-/usr/bin/python3}
sizes="10000|100000|1000000"
[[ "${1:-}" == "--no-1m" ]] && sizes="10000|100000"
out=$(mktemp -d)
trap 'rm -rf "${out}"' EXIT
echo "machine: $(nproc) cores, $(uptime | sed 's/.*load/load/'), lidarpr $(git rev-parse --short HEAD)" \
  "$(git diff --quiet HEAD -- src || echo '(with uncommitted changes)')" >&2
run() {  # run NAME PROGRAM ARGS...: Google Benchmark JSON into $out/NAME.json
  local name=$1
  shift
  "$@" --benchmark_format=json >"${out}/${name}.json" 2>"${out}/${name}.log"
}
run scancontext "${BENCH}/scancontext_bench" \
  --benchmark_filter='BM_ScanContextDescribe|BM_ScanContextDistance' --benchmark_repetitions=5
run verification "${BENCH}/verification_bench"
run curvature "${BENCH}/projection_bench" --benchmark_filter='BM_CurvatureExact' \
  --benchmark_repetitions=3
run map "${BENCH}/map_bench" \
  --benchmark_filter="BM_MapSearchFlat/(${sizes})/[01]/|BM_MapSearchHnsw/(${sizes})/[01]/64/|BM_MapSearchIvf/(${sizes})/[01]/16/"
"${PYTHON}" - "${out}" <<'PY'
import json, sys
folder = sys.argv[1]

def runs(name):
    return [b for b in json.load(open(f"{folder}/{name}.json"))["benchmarks"]
            if b.get("run_type") == "iteration"]

PER_MS = {"ms": 1.0, "us": 1e3, "ns": 1e6}

def best(name, prefix, unit, whole_name=False):
    """The fastest repetition of `prefix` (or of exactly that name), in `unit`."""
    return min(b["real_time"] * PER_MS[unit] / PER_MS[b["time_unit"]]
               for b in runs(name)
               if (b["name"] == prefix if whole_name else b["name"].startswith(prefix)))

print("| figure | lidarpr now | reference | target (issue 32) |")
print("|---|---:|---:|---:|")
print(f"| Scan Context, one scan (best of 5) | {best('scancontext', 'BM_ScanContextDescribe', 'ms'):.2f} ms"
      " | original 2.1 ms; lidarpr at ccec9bf 2.8 ms | <= 1.5 ms |")
print(f"| Scan Context, one pair (best of 5) | {best('scancontext', 'BM_ScanContextDistance', 'us'):.1f} us"
      " | original 32 us; lidarpr at ccec9bf 21 us | <= 15 us |")
v = {b["label"]: b for b in runs("verification") if b["name"].startswith("BM_Verify/")}
fast, pcl, icp = v["fast_gicp"], v["PCL gicp"], v["PCL icp"]
def pairs(b):
    return (f"{b['accepted']:.0f}/17 accepted, max {b['max_err_m']:.3f} m / "
            f"{b['max_err_deg']:.2f} deg")
print(f"| verification of a real pair, 0.5 m voxels | fast_gicp {fast['real_time']:.1f} ms "
      f"({pairs(fast)}) | PCL GICP {pcl['real_time']:.0f} ms ({pairs(pcl)}); PCL ICP "
      f"{icp['real_time']:.0f} ms ({pairs(icp)}) | <= 30 ms, all within 0.3 m / 1 deg |")
off = [b for b in runs("verification") if b["name"].startswith("BM_VerifyFromOffGuess")][0]
print(f"| the same from a guess 1.5 m / 0.5 m / 5 deg off | {off['real_time']:.1f} ms ({pairs(off)})"
      " | | all 17 |")
other = {b["name"].split("/")[0]: b for b in runs("verification")}
print(f"| per place, once: voxel cloud / plane normals | {other['BM_VerificationCloud']['real_time']:.1f}"
      f" / {other['BM_PrepareNormals']['real_time']:.1f} ms | | |")
print(f"| exact curvature K = 30, one HDL-64E scan (best of 3) | {best('curvature', 'BM_CurvatureExact', 'ms', whole_name=True):.0f} ms"
      f" | nanoflann per point (lidarpr up to aab276a) {best('curvature', 'BM_CurvatureExactNanoflann', 'ms'):.0f} ms;"
      " at ccec9bf about 120 ms | <= 60 ms |")
print()
print("| places | gates | Flat p50 / p95 [ms], recall@1 | HNSW32 (efSearch 64) | IVF1024,Flat (nprobe 16) |")
print("|---:|---|---:|---:|---:|")
gates = {"0": "exclusion 30 s only", "1": "exclusion + radius 10 m"}
cells = {}
for b in runs("map"):
    parts = b["name"].split("/")
    index = parts[0].replace("BM_MapSearch", "")
    cells[(int(parts[1]), parts[2], index)] = (
        f"{b['p50_ms']:.2f} / {b['p95_ms']:.2f}, {b['recall_at_1']:.3f}")
for size, gate in sorted({(k[0], k[1]) for k in cells}):
    row = " | ".join(cells.get((size, gate, index), "") for index in ("Flat", "Hnsw", "Ivf"))
    print(f"| {size:,} | {gates[gate]} | {row} |")
print("\nTargets (issue 32): p95 <= 5 ms and recall@1 >= 0.99 against the exact search of the "
      "same gates, at 1M places.")
PY
