# NCLT (HDL-32E, mounted upside down: read as (x, -y, -z) like the paper's code).
# Database 2012-01-15, every second frame; queries are the later sessions.
#   export NCLT_ROOT=/data/nclt   (holds <date>/velodyne_sync and ground_truth/)
dataset:
  format: nclt
  root: ${NCLT_ROOT:-data/nclt}
  nclt_axes: paper
preprocess:
  roi: {x_min: -40, x_max: 40, y_min: -40, y_max: 40, z_min: -15, z_max: 15}
  curvature: {k: 20}
eval:
  regime: inter
  inter: {database_stride: 2}
