# Online loop closure with and without the radius gate and the geometric verification
# (docs/benchmarks.md, section loop): a simulated HDL-64E session driving a 300 m route out
# and back twice, so that places are revisited in both directions (range images and the
# mean+std head: a column shift for the reverse drive, which global pooling absorbs);
# session 01 (another lane, more change) calibrates the threshold. Tiny random-init
# backbone, untrained: what the policy contributes, not what a trained DINOv3 reaches.
#   bash scripts/loop_benchmark.sh
experiment: loop_benchmark
seed: 1024
output: {root: "${LIDARPR_OUTPUTS:-outputs}", progress: "off"}
simulation:
  format: kitti
  root: ${LIDARPR_LOOP_DATA:-data/loop_benchmark}/kitti
  sensor: hdl64e
  trajectory: {shape: out_and_back, length: 300, laps: 2, frame_distance: 2.0}
  sessions:
    - {name: "00", change: 0.1}
    - {name: "01", lateral_offset: 3.5, change: 0.3}
dataset:
  format: kitti
  root: ${LIDARPR_LOOP_DATA:-data/loop_benchmark}/kitti
  sequences: ["00", "01"]
  sensor: {model: hdl64e}
preprocess:
  curvature: {method: fast, k: 16}
model:
  backbone: ${LIDARPR_LOOP_DATA:-data/loop_benchmark}/dinov3_tiny.pt
  device: cpu
  head: {type: mean_std}
train: {data: {projection: range}}
eval: {positive_distance: 5.0}
loop:
  policy:
    exclude_recent_s: 20.0
    radius_gate: true
    radius_m: 10.0
    drift_per_m: 0.02
    verification: {method: none, voxel_size_m: 0.5}
  odometry: {translation_noise: 0.01, yaw_noise_deg_per_m: 0.02}
  calibration: {target: max_f1}
  threshold_file: ${LIDARPR_LOOP_DATA:-data/loop_benchmark}/loop_threshold.json
