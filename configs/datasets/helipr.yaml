# HeLiPR Roundabout (Velodyne VLP-16). Database: the first 3/4 of each sequence.
#   export HELIPR_ROOT=/data/helipr   (holds <Seq>/LiDAR/Velodyne and <Seq>/LiDAR_GT)
dataset:
  format: helipr
  root: ${HELIPR_ROOT:-data/helipr}
  helipr: {sensor: Velodyne}
preprocess:
  roi: {x_min: -40, x_max: 40, y_min: -40, y_max: 40, z_min: -100, z_max: 100}
  curvature: {k: 50}
eval:
  regime: intra
  intra: {split_fraction: 0.75}
