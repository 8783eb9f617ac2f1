# The quickstart (scripts/quickstart.sh): a simulated KITTI-format world driven in five
# sessions, a tiny random-init DINOv3-architecture backbone, brief training, and
# evaluation on held-out sessions for all four projections. Training: sessions 00 (the
# base drive) and 03 (reverse, on 00's line, changes) in one world frame, so a revisit in
# the other direction or lane is a positive; validation (which picks `best`): session 04
# (another lane offset, heavier changes, moving objects). Evaluation, never seen in
# training or validation: database 01 (other lane, changed parked cars and vegetation),
# queries 02 (driven in reverse, changes, moving objects). Sizes are small so it runs in
# minutes on two CPU cores; the paper's sizes are the defaults (see configs/projections/
# and experiments/).
# Lanes (road 7 m, lateral_offset is to the left of the right-hand lane in each session's
# direction of travel): 00 and 03 drive one line (03 in reverse), 01 and 02 the other lane
# 3.5 m away (02 in reverse), 04 a line 1.5 m left of 00's. So training (00 + 03) and
# evaluation (02 vs 01) both pair a drive with its reverse on the same line; the pairs
# across lanes, which the untrained model does not recognise, are what
# configs/learning_check.yaml trains and evaluates on.
# Every path below sits under $LIDARPR_QUICKSTART (default data/quickstart), and run
# folders under $LIDARPR_OUTPUTS (default outputs), so a test can run it all elsewhere.
experiment: quickstart
seed: 1024
output: {root: "${LIDARPR_OUTPUTS:-outputs}"}
simulation:
  world: outdoor
  format: kitti
  root: ${LIDARPR_QUICKSTART:-data/quickstart}/kitti
  sensor: hdl64e
  trajectory: {shape: loop, length: 320, laps: 2, frame_distance: 2.0}
  sessions:
    - {name: "00"}
    - {name: "01", lateral_offset: 3.5, change: 0.3}
    - {name: "02", reverse: true, change: 0.3, dynamic_density: 1.0}
    - {name: "03", reverse: true, lateral_offset: 3.5, change: 0.3}
    - {name: "04", lateral_offset: 1.5, change: 0.5, dynamic_density: 0.5}
dataset:
  format: kitti
  root: ${LIDARPR_QUICKSTART:-data/quickstart}/kitti
  sequences: ["00", "01", "02", "03", "04"]
preprocess:
  curvature: {k: 16}
projection:
  bev: {height: 128, width: 128}
  polar: {height: 128, width: 128}
  range: {height: 32, width: 256, native_width: 256}
  front: {height: 32, width: 128, native_width: 128}
cache:
  root: ${LIDARPR_QUICKSTART:-data/quickstart}/cache
model:
  backbone: ${LIDARPR_QUICKSTART:-data/quickstart}/dinov3_tiny.pt
  lora: {rank: 4, alpha: 8, dropout: 0.0}
  head:
    type: netvlad
    netvlad: {clusters: 16}
train:
  epochs: 4
  # blank_frames: skip. Should the front view's 90 degrees see nothing inside the ROI (the
  # previous simulated world had such frames where the road ran into open ground; the
  # current one has none), training leaves them out, with a warning naming them, instead
  # of refusing the sequence.
  data: {sequences: ["00", "03"], frames: 0, shared_frame: true, blank_frames: skip}
  validation: {sequence: "04"}
