# NetVLAD head with the released code's 32 clusters (24,576-D for ViT-B), k-means initialised.
model:
  head:
    type: netvlad
    netvlad: {clusters: 32}
