# Paper, training: bev projection, mean_std head, DINOv3 ViT-B/16 + LoRA, on the first 3000
# frames of KITTI 00 (positives < 5 m, negatives > 10 m, 10 negatives, hard mining at epoch 0
# and every 2 epochs, AdamW LoRA 1e-5 / head 1e-3, 50 epochs: the train section's defaults).
# The best checkpoint is chosen on a held-out tail of these frames, never on a test sequence.
base:
  - ../../configs/model/dinov3_vitb16.yaml
  - ../../configs/heads/mean_std.yaml
  - ../../configs/datasets/kitti.yaml
  - ../../configs/projections/bev.yaml
experiment: train_kitti00_bev_mean_std
dataset:
  sequences: ["00"]
  selection: {first: 0, last: 2999}
train:
  data: {sequences: ["00"]}
