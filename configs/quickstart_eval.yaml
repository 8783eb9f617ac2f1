# The quickstart's evaluation: each projection's untrained model (zero LoRA, k-means
# initialised head) beside the briefly trained one, on the held-out sessions: database =
# session 01 (other lane, changes), queries = session 02 (01's line driven in reverse, changes,
# moving objects), inter-sequence. scripts/quickstart.sh writes the banks with
# `lidarpr export`, then runs
#   lidarpr eval-batch configs/quickstart_eval.yaml
base: quickstart.yaml
experiment: quickstart_eval
eval:
  regime: inter
  batch:
    - {name: bev_untrained, group: "bev", bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/untrained_bev/02", database_bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/untrained_bev/01"}
    - {name: bev_trained, group: "bev", bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/trained_bev/02", database_bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/trained_bev/01"}
    - {name: polar_untrained, group: "polar", bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/untrained_polar/02", database_bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/untrained_polar/01"}
    - {name: polar_trained, group: "polar", bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/trained_polar/02", database_bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/trained_polar/01"}
    - {name: range_untrained, group: "range", bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/untrained_range/02", database_bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/untrained_range/01"}
    - {name: range_trained, group: "range", bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/trained_range/02", database_bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/trained_range/01"}
    - {name: front_untrained, group: "front", bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/untrained_front/02", database_bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/untrained_front/01"}
    - {name: front_trained, group: "front", bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/trained_front/02", database_bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/trained_front/01"}
