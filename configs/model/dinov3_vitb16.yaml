# DINOv3 ViT-B/16 with LoRA as in the paper's released code (r 16, alpha 32, dropout 0.1).
# The TorchScript file comes from the official checkpoint:
#   /usr/bin/python3 scripts/export_dinov3.py \
#       --weights dinov3_vitb16_pretrain_lvd1689m-73cec8be.pth --preset vitb16 \
#       --output models/dinov3_vitb16.pt
# Set LIDARPR_DINOV3 to use another path.
model:
  backbone: ${LIDARPR_DINOV3:-models/dinov3_vitb16.pt}
  device: auto
  lora: {enabled: true, rank: 16, alpha: 32, dropout: 0.1}
