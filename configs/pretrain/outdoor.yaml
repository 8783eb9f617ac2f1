# A pretraining world for the quickstart's stand-in backbone (configs/quickstart_pretrain.yaml):
# an outdoor street world that is not the evaluation world: its own seed (the streets,
# blocks, trees and parked cars differ), a figure-eight route of another length, four
# sessions that pair lanes and directions. The sensor, preprocessing and projections are
# the quickstart's (base), so the backbone learns the images it is later adapted on.
base: ../quickstart.yaml
experiment: pretrain_outdoor
seed: 7
simulation:
  world: outdoor
  root: ${LIDARPR_QUICKSTART:-data/quickstart}/pretrain/outdoor/kitti
  trajectory: {shape: figure_eight, length: 260, laps: 1, frame_distance: 2.0}
  sessions:
    - {name: "00"}
    - {name: "01", lateral_offset: 3.5, change: 0.3}
    - {name: "02", reverse: true, change: 0.3, dynamic_density: 1.0}
    - {name: "03", reverse: true, lateral_offset: 3.5, change: 0.5}
dataset:
  root: ${LIDARPR_QUICKSTART:-data/quickstart}/pretrain/outdoor/kitti
  sequences: ["00", "01", "02", "03"]
cache:
  root: ${LIDARPR_QUICKSTART:-data/quickstart}/pretrain/outdoor/cache
train:
  # Same-pass neighbours (2 and 4 m along one drive) teach little: positives come from the
  # other sessions.
  tuples: {exclude_frames: 3}
