# The quickstart's evaluation on the held-out sessions, inter-sequence: queries = session
# 01 (forward, other lane, changes) against database = session 03 (reverse, 00's line,
# changes), entries `{describer}`; and the same queries against database = session 05
# (forward, 00's line, changes: a lane apart, the same way), entries `{describer}_same_way`,
# the pair on which the front view's 90 degrees can see what the query saw. Per projection:
# the random-init backbone, the pretrained stand-in before training (zero LoRA) and after
# LoRA training; and the training-free Scan Context baseline.
# scripts/quickstart.sh writes the banks with `lidarpr export`, then runs
#   lidarpr eval-batch configs/quickstart_eval.yaml
# Two grids (docs/evaluation.md, "Grids") expand to 13 entries each.
base: quickstart.yaml
experiment: quickstart_eval
eval:
  regime: inter
  batch_grid:
    - dataset: quickstart
      describers: &describers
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
    - dataset: quickstart
      describers: *describers
      sequences: ["01"]
      regime: inter
      name: "{describer}_same_way"
      group: "{dataset}/{sequence} vs 05"
      bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/{describer}/{sequence}"
      database_bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/{describer}/05"
