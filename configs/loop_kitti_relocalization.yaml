# Relocalisation in a prior map (docs/benchmarks.md, section loop): a simulated HDL-64E
# session driven along the real KITTI 00 trajectory (../shared/data/trajectories), a frame
# every 3 m, is replayed with drifting odometry and saved as a map (session 00); two later
# sessions, another lane (01) and a reverse drive in the opposite lane (02), are replayed
# against it with their pose estimates in their own frame (`lidarpr loop --map <map>
# --relocalize`): matched against the whole map until the first verified match gives the
# transform between the frames, then gated in the map's frame. Session 03 (reverse, on the
# map's line) is the validation session Scan Context's threshold is calibrated on. Tiny
# random-init backbone, untrained, beside Scan Context.
#   bash scripts/loop_relocalization_benchmark.sh
experiment: loop_relocalization_${LIDARPR_TRAJECTORY:-00}
seed: 1024
output: {root: "${LIDARPR_OUTPUTS:-outputs}", progress: "off"}
simulation:
  format: kitti
  root: ${LIDARPR_LOOP_DATA:-data/loop_kitti}/relocalization_${LIDARPR_TRAJECTORY:-00}
  sensor: hdl64e
  trajectory:
    source: file
    poses_file: ${LIDARPR_SHARED:-../shared}/data/trajectories/kitti_${LIDARPR_TRAJECTORY:-00}_poses.txt
    times_file: ${LIDARPR_SHARED:-../shared}/data/trajectories/kitti_${LIDARPR_TRAJECTORY:-00}_times.txt
    frame_distance: 3.0
  sessions:
    - {name: "00", change: 0.1}
    - {name: "01", lateral_offset: 3.5, change: 0.3}
    - {name: "02", reverse: true, change: 0.3}
    - {name: "03", reverse: true, lateral_offset: 3.5, change: 0.3}
dataset:
  format: kitti
  root: ${LIDARPR_LOOP_DATA:-data/loop_kitti}/relocalization_${LIDARPR_TRAJECTORY:-00}
  sequences: ["00", "01", "02", "03"]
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
    threshold: 0.005
    verification: {method: fast_gicp, voxel_size_m: 0.5}
  odometry: {translation_noise: 0.01, yaw_noise_deg_per_m: 0.01, scale_error: 0.01,
             yaw_bias_deg_per_m: 0.01}
