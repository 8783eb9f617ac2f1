# Loop closures that correct a trajectory (docs/benchmarks.md, section loop): a simulated
# HDL-64E session driven along a real KITTI trajectory (../shared/data/trajectories; 00 and
# 05 revisit the same way, 08 in reverse), a frame every 3 m, replayed with drifting
# odometry through the recognizer, fast_gicp verification and the pose graph. Session 01
# (another lane, more change, along the same route) is the validation session
# (`lidarpr loop calibrate`). Tiny random-init backbone, untrained: what the loop-closure
# machinery does with it.
#   bash scripts/loop_trajectory_benchmark.sh [00 05 08]
experiment: loop_kitti_${LIDARPR_TRAJECTORY:-00}
seed: 1024
output: {root: "${LIDARPR_OUTPUTS:-outputs}", progress: "off"}
simulation:
  format: kitti
  root: ${LIDARPR_LOOP_DATA:-data/loop_kitti}/kitti_${LIDARPR_TRAJECTORY:-00}
  sensor: hdl64e
  trajectory:
    source: file
    poses_file: ${LIDARPR_SHARED:-../shared}/data/trajectories/kitti_${LIDARPR_TRAJECTORY:-00}_poses.txt
    times_file: ${LIDARPR_SHARED:-../shared}/data/trajectories/kitti_${LIDARPR_TRAJECTORY:-00}_times.txt
    frame_distance: 3.0
  sessions:
    - {name: "00", change: 0.1}
    - {name: "01", lateral_offset: 3.5, change: 0.3}
dataset:
  format: kitti
  root: ${LIDARPR_LOOP_DATA:-data/loop_kitti}/kitti_${LIDARPR_TRAJECTORY:-00}
  sequences: ["00", "01"]
  sensor: {model: hdl64e}
preprocess:
  curvature: {method: fast, k: 16}
model:
  backbone: ${LIDARPR_LOOP_DATA:-data/loop_kitti}/dinov3_tiny.pt
  device: cpu
  head: {type: mean_std}
train: {data: {projection: range}}
eval: {positive_distance: 5.0}
loop:
  policy:
    exclude_recent_s: 30.0
    radius_gate: true
    radius_m: 10.0
    drift_per_m: 0.03
    # Above the max-F1 threshold calibrated on session 01 without verification (0.0022):
    # fast_gicp rejects what the looser threshold lets through.
    threshold: 0.005
    verification: {method: fast_gicp, voxel_size_m: 0.5}
  # About 1 % of distance and 0.01 deg/m: a random walk plus the systematic part real
  # LiDAR odometry has (a scale error, a heading that creeps one way).
  odometry: {translation_noise: 0.01, yaw_noise_deg_per_m: 0.01, scale_error: 0.01,
             yaw_bias_deg_per_m: 0.01}
pose_graph:
  optimize: true
