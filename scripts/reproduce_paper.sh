#!/usr/bin/env bash
# Reproduces the paper's Table III (and, when WAREHOUSE_ROOT is set, its WAREHOUSE table):
# trains the 4 projections x 2 heads on the first 3000 frames of KITTI 00, exports
# descriptor banks of the test sequences with each best checkpoint and with the Scan Context
# baseline, runs the batch evaluation and prints the summary beside the paper's published
# numbers.
#
# Needs (checked first, before any work starts):
#   KITTI_ROOT      KITTI odometry root holding sequences/ and poses/ (00, 02, 05, 06)
#   NCLT_ROOT       NCLT root holding <date>/velodyne_sync/ and ground_truth/
#   HELIPR_ROOT     HeLiPR root holding Roundabout01..03/
#   LIDARPR_DINOV3  the DINOv3 ViT-B/16 TorchScript file (default models/dinov3_vitb16.pt)
# Optional: WAREHOUSE_ROOT, LIDARPR_BANKS (default outputs/banks), LIDARPR (the binary).
set -euo pipefail
cd "$(dirname "$0")/.."
LIDARPR=${LIDARPR:-./build/lidarpr}
export LIDARPR_BANKS=${LIDARPR_BANKS:-outputs/banks}
export LIDARPR_DINOV3=${LIDARPR_DINOV3:-models/dinov3_vitb16.pt}

die() { echo "reproduce_paper.sh: $*" >&2; exit 1; }

[[ -x ${LIDARPR} ]] || die "no lidarpr binary at ${LIDARPR}: run 'bash scripts/build.sh' first"
if [[ ! -f ${LIDARPR_DINOV3} ]]; then
  die "no DINOv3 TorchScript file at ${LIDARPR_DINOV3}. Download the official checkpoint
  dinov3_vitb16_pretrain_lvd1689m-73cec8be.pth (facebookresearch/dinov3 on GitHub, after
  accepting its licence), then export it:
    /usr/bin/python3 scripts/export_dinov3.py --weights dinov3_vitb16_pretrain_lvd1689m-73cec8be.pth \\
        --preset vitb16 --output ${LIDARPR_DINOV3}"
fi
need_dir() {  # need_dir VAR path-inside description
  local root=${!1:-}
  [[ -n ${root} ]] || die "$1 is not set: $3"
  [[ -d ${root}/$2 ]] || die "$1=${root} has no $2/: $3"
}
need_dir KITTI_ROOT sequences/00/velodyne "the KITTI odometry dataset (velodyne scans and poses 00-10)"
need_dir KITTI_ROOT poses "the KITTI odometry ground-truth poses"
need_dir NCLT_ROOT ground_truth "NCLT sessions 2012-01-15, 2012-02-04, 2012-06-15, 2013-02-23 with ground truth"
need_dir HELIPR_ROOT Roundabout01 "HeLiPR Roundabout01-03 (Velodyne scans and LiDAR_GT)"
for date in 2012-01-15 2012-02-04 2012-06-15 2013-02-23; do
  need_dir NCLT_ROOT ${date}/velodyne_sync "NCLT session ${date}"
done

latest_run() { ls -td "outputs/$1"/*/ 2>/dev/null | head -n 1; }

for head in netvlad mean_std; do
  for projection in bev polar range front; do
    experiment=train_kitti00_${projection}_${head}
    run=$(latest_run "${experiment}")
    if [[ -z ${run} || ! -e ${run}/checkpoints/best ]]; then
      "${LIDARPR}" cache build "experiments/paper/${experiment}.yaml"
      "${LIDARPR}" train "experiments/paper/${experiment}.yaml"
      run=$(latest_run "${experiment}")
    fi
    checkpoint=${run}checkpoints/best
    for dataset in kitti nclt helipr ${WAREHOUSE_ROOT:+warehouse}; do
      config=experiments/paper/export_${dataset}.yaml
      for sequence in $(PROJECTION=${projection} HEAD=${head} "${LIDARPR}" config show "${config}" |
                        sed -n 's/^  sequences: \[\(.*\)\]$/\1/p' | tr -d '",'); do
        bank=${LIDARPR_BANKS}/${dataset}_${sequence}_${projection}_${head}
        [[ -f ${bank}/meta.json ]] && continue
        PROJECTION=${projection} HEAD=${head} "${LIDARPR}" cache build "${config}" --sequence "${sequence}"
        PROJECTION=${projection} HEAD=${head} "${LIDARPR}" export "${config}" \
          --checkpoint "${checkpoint}" --sequence "${sequence}" --out "${bank}"
      done
    done
  done
done

# The Scan Context baseline on the same frames (training-free: no cache, no checkpoint).
for dataset in kitti nclt helipr ${WAREHOUSE_ROOT:+warehouse}; do
  config=experiments/paper/export_${dataset}.yaml
  sequences=$("${LIDARPR}" config show "${config}" | sed -n 's/^  sequences: \[\(.*\)\]$/\1/p' | tr -d '",')
  for sequence in ${sequences}; do
    bank=${LIDARPR_BANKS}/${dataset}_${sequence}_scan_context
    [[ -f ${bank}/meta.json ]] && continue
    "${LIDARPR}" export "${config}" --set describer=scan_context --sequence "${sequence}" \
      --out "${bank}"
  done
done

"${LIDARPR}" eval-batch experiments/paper/table3.yaml
if [[ -n ${WAREHOUSE_ROOT:-} ]]; then
  "${LIDARPR}" eval-batch experiments/paper/warehouse.yaml
fi
