# The paper's WAREHOUSE domain, or any user's own data: a folder of PCD files per
# sequence with TUM poses (Hesai XT32M2X; poses from DLO odometry in the paper).
#   export WAREHOUSE_ROOT=/data/warehouse   (holds <sequence>/scans/*.pcd, <sequence>/poses.txt)
dataset:
  format: generic
  root: ${WAREHOUSE_ROOT:-data/warehouse}
  sensor: {model: xt32m2x}
  generic: {scan_format: pcd, scans: scans, pose_format: tum, poses: poses.txt}
preprocess:
  roi: {x_min: -40, x_max: 40, y_min: -40, y_max: 40, z_min: -15, z_max: 15}
  curvature: {k: 30}
eval:
  regime: intra
  intra: {split_fraction: 0.75}
