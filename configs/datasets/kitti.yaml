# KITTI odometry (HDL-64E) with the paper's preprocessing: ROI x, y in (-40, 40),
# z in (-1.5, 1.5), curvature from 30 neighbours. Give the dataset root once:
#   export KITTI_ROOT=/data/kitti/dataset   (holds sequences/ and poses/)
dataset:
  format: kitti
  root: ${KITTI_ROOT:-data/kitti/dataset}
preprocess:
  roi: {x_min: -40, x_max: 40, y_min: -40, y_max: 40, z_min: -1.5, z_max: 1.5}
  curvature: {k: 30}
eval:
  regime: intra
  positive_distance: 5.0
