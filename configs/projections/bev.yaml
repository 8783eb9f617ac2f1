# Only the bev projection is cached and trained on.
projection:
  bev: {enabled: true}
  polar: {enabled: false}
  range: {enabled: false}
  front: {enabled: false}
train:
  data: {projection: bev}
