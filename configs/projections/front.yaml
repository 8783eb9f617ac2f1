# Only the front projection is cached and trained on.
projection:
  front: {enabled: true}
  bev: {enabled: false}
  polar: {enabled: false}
  range: {enabled: false}
train:
  data: {projection: front}
