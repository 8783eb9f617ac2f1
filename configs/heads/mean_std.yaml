# Mean+std head: per-channel spatial mean and standard deviation (1536-D for ViT-B).
model:
  head: {type: mean_std}
