# Paper, evaluation side: descriptor banks of the kitti test sequences, computed with a
# model trained by experiments/paper/train_kitti00_<projection>_<head>.yaml. The projection
# and head are chosen with PROJECTION and HEAD (scripts/reproduce_paper.sh sets them):
#   PROJECTION=polar HEAD=netvlad lidarpr export experiments/paper/export_kitti.yaml \
#       --checkpoint <train run>/checkpoints/best --sequence <name> --out <bank dir>
base:
  - ../../configs/model/dinov3_vitb16.yaml
  - ../../configs/heads/${HEAD:-netvlad}.yaml
  - ../../configs/datasets/kitti.yaml
  - ../../configs/projections/${PROJECTION:-polar}.yaml
experiment: export_kitti
dataset:
  sequences: ["02", "05", "06"]
