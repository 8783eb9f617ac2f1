# The quickstart's evaluation on the held-out sessions: queries = session 01 (forward,
# other lane, changes) against database = session 03 (reverse, 00's line, changes),
# inter-sequence. Per projection: the random-init backbone (zero LoRA, k-means head), the
# pretrained stand-in before training (zero LoRA, k-means head) and after LoRA training;
# and the training-free Scan Context baseline.
# scripts/quickstart.sh writes the banks with `lidarpr export`, then runs
#   lidarpr eval-batch configs/quickstart_eval.yaml
# One grid (docs/evaluation.md, "Grids") expands to the 13 entries.
base: quickstart.yaml
experiment: quickstart_eval
eval:
  regime: inter
  batch_grid:
    - dataset: quickstart
      describers:
        - {name: random_bev, projection: bev, head: random}
        - {name: untrained_bev, projection: bev, head: untrained}
        - {name: trained_bev, projection: bev, head: trained}
        - {name: random_polar, projection: polar, head: random}
        - {name: untrained_polar, projection: polar, head: untrained}
        - {name: trained_polar, projection: polar, head: trained}
        - {name: random_range, projection: range, head: random}
        - {name: untrained_range, projection: range, head: untrained}
        - {name: trained_range, projection: range, head: trained}
        - {name: random_front, projection: front, head: random}
        - {name: untrained_front, projection: front, head: untrained}
        - {name: trained_front, projection: front, head: trained}
        - {name: scan_context}
      sequences: ["01"]
      regime: inter
      name: "{describer}"
      bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/{describer}/{sequence}"
      database_bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/{describer}/03"
