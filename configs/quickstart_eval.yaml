# The quickstart's evaluation: each projection's untrained model (zero LoRA, k-means
# initialised head) beside the briefly trained one, and the training-free Scan Context
# baseline, on the held-out sessions: database = session 01 (other lane, changes), queries
# = session 02 (01's line driven in reverse, changes, moving objects), inter-sequence.
# scripts/quickstart.sh writes the banks with `lidarpr export`, then runs
#   lidarpr eval-batch configs/quickstart_eval.yaml
# One grid (docs/evaluation.md, "Grids") expands to the 9 entries.
base: quickstart.yaml
experiment: quickstart_eval
eval:
  regime: inter
  batch_grid:
    - dataset: quickstart
      describers:
        - {name: untrained_bev, projection: bev, head: untrained}
        - {name: trained_bev, projection: bev, head: trained}
        - {name: untrained_polar, projection: polar, head: untrained}
        - {name: trained_polar, projection: polar, head: trained}
        - {name: untrained_range, projection: range, head: untrained}
        - {name: trained_range, projection: range, head: trained}
        - {name: untrained_front, projection: front, head: untrained}
        - {name: trained_front, projection: front, head: trained}
        - {name: scan_context}
      sequences: ["02"]
      regime: inter
      name: "{describer}"
      bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/{describer}/{sequence}"
      database_bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/{describer}/01"
