# The quickstart (scripts/quickstart.sh): a simulated KITTI-format world driven in five
# sessions, a tiny DINOv3-architecture backbone pretrained on two other worlds
# (configs/quickstart_pretrain.yaml: the stand-in for DINOv3's weights), brief LoRA
# training, and evaluation on held-out sessions for all four projections. Sizes are small
# so it runs in minutes on two CPU cores; the paper's sizes are the defaults (see
# configs/projections/ and experiments/).
# Lanes (road 7 m, lateral_offset is to the left of the right-hand lane in each session's
# direction of travel): 00, 03 and 05 drive one line (03 in reverse), 01 and 02 the other
# lane 3.5 m away (02 in reverse), 04 too (the same way as 00). Training and evaluation
# both pair sessions across lanes and directions, where a model has something to learn (a
# drive and its reverse on one line look alike to any backbone):
#   training    00 (forward, right lane) + 02 (reverse, the other lane, changes, moving
#               objects), one world frame: every positive across the two is a 3.5 m
#               lateral shift and a reversal;
#   validation  04 (the other lane, the same way, heavier changes, moving objects), picks
#               `best` and every choice of step 7, on pairs a lane apart as the held-out
#               ones are (04 vs 00: a lane apart, the same way; 04 vs 02: reversed);
#   evaluation  never seen in training or validation: queries 01 (forward, other lane,
#               changed parked cars and vegetation) against database 03 (reverse, 00's
#               line, changes), inter-sequence; and the same queries against database 05
#               (forward, 00's line, changes): a lane apart, the same way, the pair on
#               which a view that looks one way (the front view's 90 degrees) can match.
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
    - {name: "04", lateral_offset: 3.5, change: 0.5, dynamic_density: 0.5}
    - {name: "05", change: 0.3}
dataset:
  format: kitti
  root: ${LIDARPR_QUICKSTART:-data/quickstart}/kitti
  sequences: ["00", "01", "02", "03", "04", "05"]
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
  # Written by `lidarpr pretrain configs/quickstart_pretrain.yaml` (step 2 of the script).
  backbone: ${LIDARPR_QUICKSTART:-data/quickstart}/dinov3_tiny_pretrained.pt
  lora: {rank: 4, alpha: 8, dropout: 0.0}
  # mean+std of the patch tokens, the head the backbone was pretrained with: a NetVLAD
  # head's k-means on the 32 to 64 tokens of a 64-D backbone finds little to cluster
  # (docs/benchmarks.md, sections train and quickstart).
  head: {type: mean_std}
train:
  epochs: 4
  # blank_frames: skip. Should the front view's 90 degrees see nothing inside the ROI (the
  # previous simulated world had such frames where the road ran into open ground; the
  # current one has none), training leaves them out, with a warning naming them, instead
  # of refusing the sequence.
  data: {sequences: ["00", "02"], frames: 0, shared_frame: true, blank_frames: skip}
  validation: {sequence: "04"}
  # Semi-hard negatives: the hardest ones collapse the descriptors of a weak start model
  # (loss K x margin, every tuple violating); LoRA at 1e-3, as the paper's 1e-5 moves a
  # 64-D backbone's weights too little in 4 epochs.
  mining: {negative: semi_hard}
  optimizer:
    lora: {lr: 1.0e-3}
