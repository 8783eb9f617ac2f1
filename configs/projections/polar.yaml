# Only the polar projection is cached and trained on.
projection:
  polar: {enabled: true}
  bev: {enabled: false}
  range: {enabled: false}
  front: {enabled: false}
train:
  data: {projection: polar}
