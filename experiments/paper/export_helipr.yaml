# Paper, evaluation side: descriptor banks of the helipr test sequences, computed with a
# model trained by experiments/paper/train_kitti00_<projection>_<head>.yaml. The projection
# and head are chosen with PROJECTION and HEAD (scripts/reproduce_paper.sh sets them):
#   PROJECTION=polar HEAD=netvlad lidarpr export experiments/paper/export_helipr.yaml \
#       --checkpoint <train run>/checkpoints/best --sequence <name> --out <bank dir>
base:
  - ../../configs/model/dinov3_vitb16.yaml
  - ../../configs/heads/${HEAD:-netvlad}.yaml
  - ../../configs/datasets/helipr.yaml
  - ../../configs/projections/${PROJECTION:-polar}.yaml
experiment: export_helipr
dataset:
  sequences: ["Roundabout01", "Roundabout02", "Roundabout03"]
