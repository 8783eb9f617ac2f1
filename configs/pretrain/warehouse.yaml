# A pretraining world of the other kind (configs/quickstart_pretrain.yaml): the warehouse
# preset (a hall with racks and columns over part of the route, yards outside), its own
# seed and a loop of another length; sessions pair aisles and directions.
base: ../quickstart.yaml
experiment: pretrain_warehouse
seed: 11
simulation:
  world: warehouse
  root: ${LIDARPR_QUICKSTART:-data/quickstart}/pretrain/warehouse/kitti
  trajectory: {shape: loop, length: 240, laps: 1, frame_distance: 2.0}
  sessions:
    - {name: "00"}
    - {name: "01", lateral_offset: 3.0, change: 0.3}
    - {name: "02", reverse: true, change: 0.3, dynamic_density: 1.0}
    - {name: "03", reverse: true, lateral_offset: 3.0, change: 0.5}
dataset:
  root: ${LIDARPR_QUICKSTART:-data/quickstart}/pretrain/warehouse/kitti
  sequences: ["00", "01", "02", "03"]
cache:
  root: ${LIDARPR_QUICKSTART:-data/quickstart}/pretrain/warehouse/cache
train:
  tuples: {exclude_frames: 3}
