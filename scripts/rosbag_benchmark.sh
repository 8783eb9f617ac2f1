#!/usr/bin/env bash
# Reading a robot's recordings (docs/benchmarks.md, section data, "ROS bags"): speed of each
# container against the KITTI folder the scans came from, in one run, and the peak memory of
# reading a bag larger than RAM's share.
#   1. writes the 34 KITTI 00 scans of ../shared with tests/rosbag's writers (ROS 1 bags by
#      python3-rosbag: uncompressed, bz2, lz4; MCAP: uncompressed, lz4, zstd; a ROS 2 .db3;
#      an Ouster-layout lz4 bag, organised with NaN padding) and runs build/benchmarks/rosbag_bench;
#   2. writes the scans repeated to about LIDARPR_BIG_BAG_GB (default 4) GB as one lz4 bag and
#      reads every scan with `lidarpr dataset check` under /usr/bin/time -v (peak RSS), beside
#      the same check of the KITTI folder.
# Usage: bash scripts/rosbag_benchmark.sh [benchmark args]; LIDARPR_BENCH_OUT (default
# /tmp/lidarpr-rosbag-bench) holds the recordings, removed at the end unless KEEP=1.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${LIDARPR_PYTHON:-/usr/bin/python3}
SHARED=${LIDARPR_SHARED_DIR:-../shared}
OUT=${LIDARPR_BENCH_OUT:-/tmp/lidarpr-rosbag-bench}
BUILD=${LIDARPR_BUILD:-build}
BIG_GB=${LIDARPR_BIG_BAG_GB:-4}
WRITERS=tests/rosbag
rm -rf "${OUT}" && mkdir -p "${OUT}/speed" "${OUT}/big"
[[ ${KEEP:-0} == 1 ]] || trap 'rm -rf "${OUT}"' EXIT

write() { "${PYTHON}" "${WRITERS}/$1" --shared "${SHARED}" --out "$2" "${@:3}"; }
echo "== writing the recordings (34 KITTI 00 scans, odometry poses)"
for compression in none bz2 lz4; do
  write write_ros1_bag.py "${OUT}/speed/ros1_${compression}.bag" --compression "${compression}" --poses odom
done
write write_ros1_bag.py "${OUT}/speed/ros1_lz4_ouster.bag" --compression lz4 --layout ouster --poses odom
for compression in none lz4 zstd; do
  write write_mcap.py "${OUT}/speed/mcap_${compression}.mcap" --compression "${compression}" --poses odom
done
write write_db3.py "${OUT}/speed/ros2.db3" --poses odom
ls -l "${OUT}/speed"
echo "== reading speed (build/benchmarks/rosbag_bench)"
LIDARPR_BENCH_RECORDINGS="${OUT}/speed" LIDARPR_SHARED_DIR="${SHARED}" \
  "${BUILD}/benchmarks/rosbag_bench" "$@"

echo "== peak memory: every scan of a ${BIG_GB} GB bag (lidarpr dataset check)"
scan_bytes=$(du -cb "${SHARED}"/data/kitti/sequences/00/velodyne/*.bin | tail -n 1 | cut -f1)
laps=$(( BIG_GB * 1000000000 / scan_bytes + 1 ))
write write_ros1_bag.py "${OUT}/big/big.bag" --compression lz4 --poses odom --repeat "${laps}"
ls -l "${OUT}/big/big.bag"
cat > "${OUT}/big.yaml" <<YAML
output: {progress: "off"}
dataset: {format: rosbag, root: ${OUT}/big, sequences: [big], sensor: {model: hdl64e},
          topics: {points: /points, poses: /odom}}
YAML
cat > "${OUT}/kitti.yaml" <<YAML
output: {progress: "off"}
dataset: {format: kitti, root: ${SHARED}/data/kitti, sequences: ["00"]}
YAML
for config in big kitti; do
  /usr/bin/time -v "${BUILD}/lidarpr" dataset check "${OUT}/${config}.yaml" 2> "${OUT}/${config}.time"
  grep -E "Elapsed|Maximum resident" "${OUT}/${config}.time"
done
