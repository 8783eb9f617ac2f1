projection:
  bev:
    half_extent: 1e400
