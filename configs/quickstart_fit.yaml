# The quickstart's choices on the validation session (scripts/quickstart.sh, step 6), never
# on the held-out ones: queries 04 (the validation session, on the other lane) against the
# training sessions 00 (a lane apart, the same way) and 02 (reversed, on 04's line), for
#   - each re-ranked model alone (a one-member ensemble, `--depth`): how many of the model's
#     candidates its layout re-ranking (rerank.enabled) compares;
#   - the ensemble of the re-ranked polar and BEV models, and of both with Scan Context:
#     fusion, candidates, re-ranking depth and weights.
#   lidarpr ensemble fit configs/quickstart_fit.yaml --entry <name>_00,<name>_02 ...
# Banks come from `lidarpr export` of sessions 00, 02 and 04 into $LIDARPR_QUICKSTART/banks.
base: quickstart.yaml
experiment: quickstart_fit
eval:
  regime: inter
  plots: false
  batch_grid:
    - dataset: validation
      describers: &fitted
        - name: depth_trained_bev
          ensemble: {fusion: rerank, members: [{name: fit_trained_bev}]}
        - name: depth_trained_polar
          ensemble: {fusion: rerank, members: [{name: fit_trained_polar}]}
        - name: depth_mixvpr_bev
          ensemble: {fusion: rerank, members: [{name: fit_mixvpr_bev}]}
        - name: depth_mixvpr_polar
          ensemble: {fusion: rerank, members: [{name: fit_mixvpr_polar}]}
        - name: polar_bev
          ensemble: {members: [{name: fit_mixvpr_polar}, {name: fit_mixvpr_bev}]}
        - name: polar_bev_scan_context
          ensemble:
            members: [{name: fit_mixvpr_polar}, {name: fit_mixvpr_bev}, {name: scan_context}]
      sequences: ["04"]
      regime: inter
      name: "{describer}_00"
      bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/{describer}/{sequence}"
      database_bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/{describer}/00"
    - dataset: validation
      describers: *fitted
      sequences: ["04"]
      regime: inter
      name: "{describer}_02"
      bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/{describer}/{sequence}"
      database_bank: "${LIDARPR_QUICKSTART:-data/quickstart}/banks/{describer}/02"
