# The quickstart's stand-in for pretrained weights (`lidarpr pretrain`, run by
# scripts/quickstart.sh before anything else): every weight of the tiny random-init
# DINOv3-architecture backbone trained on two worlds that are not the evaluation world
# (configs/pretrain/outdoor.yaml, configs/pretrain/warehouse.yaml), all four projections
# taking turns, metric learning across sessions (InfoNCE over in-batch pairs), every image
# turned by a random yaw (pretrain.augment_rotation) and the front view's positives facing
# the anchor's way. The quickstart then adapts this backbone with LoRA, as the paper adapts
# DINOv3. The file records its inputs; the quickstart reuses it while they are unchanged.
base: quickstart.yaml
experiment: quickstart_pretrain
model:
  backbone: ${LIDARPR_QUICKSTART:-data/quickstart}/dinov3_tiny.pt
  head: {type: mean_std}
pretrain:
  worlds: [configs/pretrain/outdoor.yaml, configs/pretrain/warehouse.yaml]
  output: ${LIDARPR_QUICKSTART:-data/quickstart}/dinov3_tiny_pretrained.pt
  steps: 3600
  batch_pairs: 16
