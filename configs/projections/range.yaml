# Only the range projection is cached and trained on.
projection:
  range: {enabled: true}
  bev: {enabled: false}
  polar: {enabled: false}
  front: {enabled: false}
train:
  data: {projection: range}
