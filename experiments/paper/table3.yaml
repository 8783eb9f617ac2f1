# Paper Table III as one batch evaluation: 4 projections x 2 heads on KITTI 02/05/06
# (intra-sequence), NCLT sessions against 2012-01-15 (inter-sequence) and HeLiPR
# Roundabout01-03 (intra, database = first 3/4). Banks come from `lidarpr export`
# (scripts/reproduce_paper.sh writes them to $LIDARPR_BANKS, default outputs/banks).
# Published numbers stand beside ours where the paper's table gives them here.
#   lidarpr eval-batch experiments/paper/table3.yaml
base: ../../configs/datasets/kitti.yaml
experiment: table3
eval:
  # KITTI splits come from eval.intra.split (the paper code's 02:3400, 05:1000, 06:1000);
  # HeLiPR has no entry there, so its database is the first 3/4 of each sequence.
  intra: {split_fraction: 0.75}
  batch:
    - name: kitti_02_bev_netvlad
      group: "kitti/02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_02_bev_netvlad
      regime: intra
      sequence: "02"
      published: {recall_at_1: 0.912, max_f1: 0.954, auc: 0.967, source: "Table III"}
      table: {block: "KITTI", row_group: "NetVLAD", row: "BEV", column: "02"}
    - name: kitti_05_bev_netvlad
      group: "kitti/05"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_05_bev_netvlad
      regime: intra
      sequence: "05"
      published: {recall_at_1: 0.949, max_f1: 0.981, auc: 0.995, source: "Table III"}
      table: {block: "KITTI", row_group: "NetVLAD", row: "BEV", column: "05"}
    - name: kitti_06_bev_netvlad
      group: "kitti/06"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_06_bev_netvlad
      regime: intra
      sequence: "06"
      published: {recall_at_1: 0.970, max_f1: 0.980, auc: 0.979, source: "Table III"}
      table: {block: "KITTI", row_group: "NetVLAD", row: "BEV", column: "06"}
    - name: kitti_02_polar_netvlad
      group: "kitti/02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_02_polar_netvlad
      regime: intra
      sequence: "02"
      published: {recall_at_1: 0.927, max_f1: 0.956, auc: 0.985, source: "Table III"}
      table: {block: "KITTI", row_group: "NetVLAD", row: "Polar", column: "02"}
    - name: kitti_05_polar_netvlad
      group: "kitti/05"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_05_polar_netvlad
      regime: intra
      sequence: "05"
      published: {recall_at_1: 0.967, max_f1: 0.986, auc: 0.997, source: "Table III"}
      table: {block: "KITTI", row_group: "NetVLAD", row: "Polar", column: "05"}
    - name: kitti_06_polar_netvlad
      group: "kitti/06"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_06_polar_netvlad
      regime: intra
      sequence: "06"
      published: {recall_at_1: 1.00, max_f1: 0.995, auc: 0.985, source: "Table III"}
      table: {block: "KITTI", row_group: "NetVLAD", row: "Polar", column: "06"}
    - name: kitti_02_range_netvlad
      group: "kitti/02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_02_range_netvlad
      regime: intra
      sequence: "02"
      published: {recall_at_1: 0.804, max_f1: 0.974, auc: 0.973, source: "Table III"}
      table: {block: "KITTI", row_group: "NetVLAD", row: "Range", column: "02"}
    - name: kitti_05_range_netvlad
      group: "kitti/05"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_05_range_netvlad
      regime: intra
      sequence: "05"
      published: {recall_at_1: 0.895, max_f1: 0.958, auc: 0.994, source: "Table III"}
      table: {block: "KITTI", row_group: "NetVLAD", row: "Range", column: "05"}
    - name: kitti_06_range_netvlad
      group: "kitti/06"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_06_range_netvlad
      regime: intra
      sequence: "06"
      published: {recall_at_1: 1.00, max_f1: 0.995, auc: 0.985, source: "Table III"}
      table: {block: "KITTI", row_group: "NetVLAD", row: "Range", column: "06"}
    - name: kitti_02_front_netvlad
      group: "kitti/02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_02_front_netvlad
      regime: intra
      sequence: "02"
      published: {recall_at_1: 0.709, max_f1: 0.915, auc: 0.897, source: "Table III"}
      table: {block: "KITTI", row_group: "NetVLAD", row: "Front view", column: "02"}
    - name: kitti_05_front_netvlad
      group: "kitti/05"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_05_front_netvlad
      regime: intra
      sequence: "05"
      published: {recall_at_1: 0.842, max_f1: 0.924, auc: 0.983, source: "Table III"}
      table: {block: "KITTI", row_group: "NetVLAD", row: "Front view", column: "05"}
    - name: kitti_06_front_netvlad
      group: "kitti/06"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_06_front_netvlad
      regime: intra
      sequence: "06"
      published: {recall_at_1: 0.98, max_f1: 0.995, auc: 0.993, source: "Table III"}
      table: {block: "KITTI", row_group: "NetVLAD", row: "Front view", column: "06"}
    - name: kitti_02_bev_mean_std
      group: "kitti/02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_02_bev_mean_std
      regime: intra
      sequence: "02"
      published: {recall_at_1: 0.785, max_f1: 0.954, auc: 0.964, source: "Table III"}
      table: {block: "KITTI", row_group: "Mean+Std", row: "BEV", column: "02"}
    - name: kitti_05_bev_mean_std
      group: "kitti/05"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_05_bev_mean_std
      regime: intra
      sequence: "05"
      published: {recall_at_1: 0.900, max_f1: 0.966, auc: 0.991, source: "Table III"}
      table: {block: "KITTI", row_group: "Mean+Std", row: "BEV", column: "05"}
    - name: kitti_06_bev_mean_std
      group: "kitti/06"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_06_bev_mean_std
      regime: intra
      sequence: "06"
      published: {recall_at_1: 0.970, max_f1: 0.989, auc: 0.992, source: "Table III"}
      table: {block: "KITTI", row_group: "Mean+Std", row: "BEV", column: "06"}
    - name: kitti_02_polar_mean_std
      group: "kitti/02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_02_polar_mean_std
      regime: intra
      sequence: "02"
      published: {recall_at_1: 0.855, max_f1: 0.964, auc: 0.976, source: "Table III"}
      table: {block: "KITTI", row_group: "Mean+Std", row: "Polar", column: "02"}
    - name: kitti_05_polar_mean_std
      group: "kitti/05"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_05_polar_mean_std
      regime: intra
      sequence: "05"
      published: {recall_at_1: 0.953, max_f1: 0.979, auc: 0.995, source: "Table III"}
      table: {block: "KITTI", row_group: "Mean+Std", row: "Polar", column: "05"}
    - name: kitti_06_polar_mean_std
      group: "kitti/06"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_06_polar_mean_std
      regime: intra
      sequence: "06"
      published: {recall_at_1: 1.00, max_f1: 0.995, auc: 0.985, source: "Table III"}
      table: {block: "KITTI", row_group: "Mean+Std", row: "Polar", column: "06"}
    - name: kitti_02_range_mean_std
      group: "kitti/02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_02_range_mean_std
      regime: intra
      sequence: "02"
      published: {recall_at_1: 0.794, max_f1: 0.970, auc: 0.948, source: "Table III"}
      table: {block: "KITTI", row_group: "Mean+Std", row: "Range", column: "02"}
    - name: kitti_05_range_mean_std
      group: "kitti/05"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_05_range_mean_std
      regime: intra
      sequence: "05"
      published: {recall_at_1: 0.901, max_f1: 0.968, auc: 0.995, source: "Table III"}
      table: {block: "KITTI", row_group: "Mean+Std", row: "Range", column: "05"}
    - name: kitti_06_range_mean_std
      group: "kitti/06"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_06_range_mean_std
      regime: intra
      sequence: "06"
      published: {recall_at_1: 1.00, max_f1: 0.995, auc: 0.985, source: "Table III"}
      table: {block: "KITTI", row_group: "Mean+Std", row: "Range", column: "06"}
    - name: kitti_02_front_mean_std
      group: "kitti/02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_02_front_mean_std
      regime: intra
      sequence: "02"
      published: {recall_at_1: 0.701, max_f1: 0.906, auc: 0.887, source: "Table III"}
      table: {block: "KITTI", row_group: "Mean+Std", row: "Front view", column: "02"}
    - name: kitti_05_front_mean_std
      group: "kitti/05"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_05_front_mean_std
      regime: intra
      sequence: "05"
      published: {recall_at_1: 0.850, max_f1: 0.932, auc: 0.977, source: "Table III"}
      table: {block: "KITTI", row_group: "Mean+Std", row: "Front view", column: "05"}
    - name: kitti_06_front_mean_std
      group: "kitti/06"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_06_front_mean_std
      regime: intra
      sequence: "06"
      published: {recall_at_1: 0.970, max_f1: 0.984, auc: 0.979, source: "Table III"}
      table: {block: "KITTI", row_group: "Mean+Std", row: "Front view", column: "06"}
    - name: nclt_2012-02-04_bev_netvlad
      group: "nclt/2012-02-04"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-02-04_bev_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_bev_netvlad
      regime: inter
      sequence: "2012-02-04"
      published: {recall_at_1: 0.776, max_f1: 0.876, auc: 0.862, source: "Table III"}
      table: {block: "NCLT", row_group: "NetVLAD", row: "BEV", column: "2012-02-04"}
    - name: nclt_2012-06-15_bev_netvlad
      group: "nclt/2012-06-15"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-06-15_bev_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_bev_netvlad
      regime: inter
      sequence: "2012-06-15"
      published: {recall_at_1: 0.744, max_f1: 0.853, auc: 0.813, source: "Table III"}
      table: {block: "NCLT", row_group: "NetVLAD", row: "BEV", column: "2012-06-15"}
    - name: nclt_2013-02-23_bev_netvlad
      group: "nclt/2013-02-23"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2013-02-23_bev_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_bev_netvlad
      regime: inter
      sequence: "2013-02-23"
      published: {recall_at_1: 0.524, max_f1: 0.697, auc: 0.623, source: "Table III"}
      table: {block: "NCLT", row_group: "NetVLAD", row: "BEV", column: "2013-02-23"}
    - name: nclt_2012-02-04_polar_netvlad
      group: "nclt/2012-02-04"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-02-04_polar_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_polar_netvlad
      regime: inter
      sequence: "2012-02-04"
      published: {recall_at_1: 0.779, max_f1: 0.876, auc: 0.868, source: "Table III"}
      table: {block: "NCLT", row_group: "NetVLAD", row: "Polar", column: "2012-02-04"}
    - name: nclt_2012-06-15_polar_netvlad
      group: "nclt/2012-06-15"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-06-15_polar_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_polar_netvlad
      regime: inter
      sequence: "2012-06-15"
      published: {recall_at_1: 0.761, max_f1: 0.867, auc: 0.874, source: "Table III"}
      table: {block: "NCLT", row_group: "NetVLAD", row: "Polar", column: "2012-06-15"}
    - name: nclt_2013-02-23_polar_netvlad
      group: "nclt/2013-02-23"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2013-02-23_polar_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_polar_netvlad
      regime: inter
      sequence: "2013-02-23"
      published: {recall_at_1: 0.520, max_f1: 0.689, auc: 0.652, source: "Table III"}
      table: {block: "NCLT", row_group: "NetVLAD", row: "Polar", column: "2013-02-23"}
    - name: nclt_2012-02-04_range_netvlad
      group: "nclt/2012-02-04"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-02-04_range_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_range_netvlad
      regime: inter
      sequence: "2012-02-04"
      published: {recall_at_1: 0.584, max_f1: 0.792, auc: 0.816, source: "Table III"}
      table: {block: "NCLT", row_group: "NetVLAD", row: "Range", column: "2012-02-04"}
    - name: nclt_2012-06-15_range_netvlad
      group: "nclt/2012-06-15"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-06-15_range_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_range_netvlad
      regime: inter
      sequence: "2012-06-15"
      published: {recall_at_1: 0.554, max_f1: 0.749, auc: 0.767, source: "Table III"}
      table: {block: "NCLT", row_group: "NetVLAD", row: "Range", column: "2012-06-15"}
    - name: nclt_2013-02-23_range_netvlad
      group: "nclt/2013-02-23"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2013-02-23_range_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_range_netvlad
      regime: inter
      sequence: "2013-02-23"
      published: {recall_at_1: 0.145, max_f1: 0.336, auc: 0.240, source: "Table III"}
      table: {block: "NCLT", row_group: "NetVLAD", row: "Range", column: "2013-02-23"}
    - name: nclt_2012-02-04_front_netvlad
      group: "nclt/2012-02-04"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-02-04_front_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_front_netvlad
      regime: inter
      sequence: "2012-02-04"
      published: {recall_at_1: 0.444, max_f1: 0.660, auc: 0.552, source: "Table III"}
      table: {block: "NCLT", row_group: "NetVLAD", row: "Front view", column: "2012-02-04"}
    - name: nclt_2012-06-15_front_netvlad
      group: "nclt/2012-06-15"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-06-15_front_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_front_netvlad
      regime: inter
      sequence: "2012-06-15"
      published: {recall_at_1: 0.371, max_f1: 0.546, auc: 0.426, source: "Table III"}
      table: {block: "NCLT", row_group: "NetVLAD", row: "Front view", column: "2012-06-15"}
    - name: nclt_2013-02-23_front_netvlad
      group: "nclt/2013-02-23"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2013-02-23_front_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_front_netvlad
      regime: inter
      sequence: "2013-02-23"
      published: {recall_at_1: 0.105, max_f1: 0.215, auc: 0.117, source: "Table III"}
      table: {block: "NCLT", row_group: "NetVLAD", row: "Front view", column: "2013-02-23"}
    - name: nclt_2012-02-04_bev_mean_std
      group: "nclt/2012-02-04"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-02-04_bev_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_bev_mean_std
      regime: inter
      sequence: "2012-02-04"
      published: {recall_at_1: 0.634, max_f1: 0.838, auc: 0.856, source: "Table III"}
      table: {block: "NCLT", row_group: "Mean+Std", row: "BEV", column: "2012-02-04"}
    - name: nclt_2012-06-15_bev_mean_std
      group: "nclt/2012-06-15"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-06-15_bev_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_bev_mean_std
      regime: inter
      sequence: "2012-06-15"
      published: {recall_at_1: 0.714, max_f1: 0.841, auc: 0.845, source: "Table III"}
      table: {block: "NCLT", row_group: "Mean+Std", row: "BEV", column: "2012-06-15"}
    - name: nclt_2013-02-23_bev_mean_std
      group: "nclt/2013-02-23"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2013-02-23_bev_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_bev_mean_std
      regime: inter
      sequence: "2013-02-23"
      published: {recall_at_1: 0.425, max_f1: 0.693, auc: 0.667, source: "Table III"}
      table: {block: "NCLT", row_group: "Mean+Std", row: "BEV", column: "2013-02-23"}
    - name: nclt_2012-02-04_polar_mean_std
      group: "nclt/2012-02-04"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-02-04_polar_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_polar_mean_std
      regime: inter
      sequence: "2012-02-04"
      published: {recall_at_1: 0.675, max_f1: 0.874, auc: 0.919, source: "Table III"}
      table: {block: "NCLT", row_group: "Mean+Std", row: "Polar", column: "2012-02-04"}
    - name: nclt_2012-06-15_polar_mean_std
      group: "nclt/2012-06-15"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-06-15_polar_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_polar_mean_std
      regime: inter
      sequence: "2012-06-15"
      published: {recall_at_1: 0.769, max_f1: 0.889, auc: 0.932, source: "Table III"}
      table: {block: "NCLT", row_group: "Mean+Std", row: "Polar", column: "2012-06-15"}
    - name: nclt_2013-02-23_polar_mean_std
      group: "nclt/2013-02-23"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2013-02-23_polar_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_polar_mean_std
      regime: inter
      sequence: "2013-02-23"
      published: {recall_at_1: 0.490, max_f1: 0.739, auc: 0.763, source: "Table III"}
      table: {block: "NCLT", row_group: "Mean+Std", row: "Polar", column: "2013-02-23"}
    - name: nclt_2012-02-04_range_mean_std
      group: "nclt/2012-02-04"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-02-04_range_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_range_mean_std
      regime: inter
      sequence: "2012-02-04"
      published: {recall_at_1: 0.514, max_f1: 0.729, auc: 0.748, source: "Table III"}
      table: {block: "NCLT", row_group: "Mean+Std", row: "Range", column: "2012-02-04"}
    - name: nclt_2012-06-15_range_mean_std
      group: "nclt/2012-06-15"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-06-15_range_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_range_mean_std
      regime: inter
      sequence: "2012-06-15"
      published: {recall_at_1: 0.479, max_f1: 0.674, auc: 0.679, source: "Table III"}
      table: {block: "NCLT", row_group: "Mean+Std", row: "Range", column: "2012-06-15"}
    - name: nclt_2013-02-23_range_mean_std
      group: "nclt/2013-02-23"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2013-02-23_range_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_range_mean_std
      regime: inter
      sequence: "2013-02-23"
      published: {recall_at_1: 0.135, max_f1: 0.287, auc: 0.196, source: "Table III"}
      table: {block: "NCLT", row_group: "Mean+Std", row: "Range", column: "2013-02-23"}
    - name: nclt_2012-02-04_front_mean_std
      group: "nclt/2012-02-04"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-02-04_front_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_front_mean_std
      regime: inter
      sequence: "2012-02-04"
      published: {recall_at_1: 0.433, max_f1: 0.643, auc: 0.548, source: "Table III"}
      table: {block: "NCLT", row_group: "Mean+Std", row: "Front view", column: "2012-02-04"}
    - name: nclt_2012-06-15_front_mean_std
      group: "nclt/2012-06-15"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-06-15_front_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_front_mean_std
      regime: inter
      sequence: "2012-06-15"
      published: {recall_at_1: 0.343, max_f1: 0.515, auc: 0.408, source: "Table III"}
      table: {block: "NCLT", row_group: "Mean+Std", row: "Front view", column: "2012-06-15"}
    - name: nclt_2013-02-23_front_mean_std
      group: "nclt/2013-02-23"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2013-02-23_front_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_front_mean_std
      regime: inter
      sequence: "2013-02-23"
      published: {recall_at_1: 0.117, max_f1: 0.225, auc: 0.118, source: "Table III"}
      table: {block: "NCLT", row_group: "Mean+Std", row: "Front view", column: "2013-02-23"}
    - name: helipr_Roundabout01_bev_netvlad
      group: "helipr/Roundabout01"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout01_bev_netvlad
      regime: intra
      sequence: "Roundabout01"
      published: {recall_at_1: 0.836, max_f1: 0.928, auc: 0.977, source: "Table III"}
      table: {block: "HeLiPR", row_group: "NetVLAD", row: "BEV", column: "RB01"}
    - name: helipr_Roundabout02_bev_netvlad
      group: "helipr/Roundabout02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout02_bev_netvlad
      regime: intra
      sequence: "Roundabout02"
      published: {recall_at_1: 0.537, max_f1: 0.712, auc: 0.772, source: "Table III"}
      table: {block: "HeLiPR", row_group: "NetVLAD", row: "BEV", column: "RB02"}
    - name: helipr_Roundabout03_bev_netvlad
      group: "helipr/Roundabout03"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout03_bev_netvlad
      regime: intra
      sequence: "Roundabout03"
      published: {recall_at_1: 0.603, max_f1: 0.866, auc: 0.947, source: "Table III"}
      table: {block: "HeLiPR", row_group: "NetVLAD", row: "BEV", column: "RB03"}
    - name: helipr_Roundabout01_polar_netvlad
      group: "helipr/Roundabout01"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout01_polar_netvlad
      regime: intra
      sequence: "Roundabout01"
      published: {recall_at_1: 0.898, max_f1: 0.941, auc: 0.979, source: "Table III"}
      table: {block: "HeLiPR", row_group: "NetVLAD", row: "Polar", column: "RB01"}
    - name: helipr_Roundabout02_polar_netvlad
      group: "helipr/Roundabout02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout02_polar_netvlad
      regime: intra
      sequence: "Roundabout02"
      published: {recall_at_1: 0.698, max_f1: 0.830, auc: 0.828, source: "Table III"}
      table: {block: "HeLiPR", row_group: "NetVLAD", row: "Polar", column: "RB02"}
    - name: helipr_Roundabout03_polar_netvlad
      group: "helipr/Roundabout03"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout03_polar_netvlad
      regime: intra
      sequence: "Roundabout03"
      published: {recall_at_1: 0.726, max_f1: 0.857, auc: 0.926, source: "Table III"}
      table: {block: "HeLiPR", row_group: "NetVLAD", row: "Polar", column: "RB03"}
    - name: helipr_Roundabout01_range_netvlad
      group: "helipr/Roundabout01"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout01_range_netvlad
      regime: intra
      sequence: "Roundabout01"
      published: {recall_at_1: 0.743, max_f1: 0.936, auc: 0.982, source: "Table III"}
      table: {block: "HeLiPR", row_group: "NetVLAD", row: "Range", column: "RB01"}
    - name: helipr_Roundabout02_range_netvlad
      group: "helipr/Roundabout02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout02_range_netvlad
      regime: intra
      sequence: "Roundabout02"
      published: {recall_at_1: 0.161, max_f1: 0.781, auc: 0.802, source: "Table III"}
      table: {block: "HeLiPR", row_group: "NetVLAD", row: "Range", column: "RB02"}
    - name: helipr_Roundabout03_range_netvlad
      group: "helipr/Roundabout03"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout03_range_netvlad
      regime: intra
      sequence: "Roundabout03"
      published: {recall_at_1: 0.464, max_f1: 0.925, auc: 0.972, source: "Table III"}
      table: {block: "HeLiPR", row_group: "NetVLAD", row: "Range", column: "RB03"}
    - name: helipr_Roundabout01_front_netvlad
      group: "helipr/Roundabout01"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout01_front_netvlad
      regime: intra
      sequence: "Roundabout01"
      published: {recall_at_1: 0.315, max_f1: 0.542, auc: 0.262, source: "Table III"}
      table: {block: "HeLiPR", row_group: "NetVLAD", row: "Front view", column: "RB01"}
    - name: helipr_Roundabout02_front_netvlad
      group: "helipr/Roundabout02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout02_front_netvlad
      regime: intra
      sequence: "Roundabout02"
      published: {recall_at_1: 0.103, max_f1: 0.988, auc: 0.975, source: "Table III"}
      table: {block: "HeLiPR", row_group: "NetVLAD", row: "Front view", column: "RB02"}
    - name: helipr_Roundabout03_front_netvlad
      group: "helipr/Roundabout03"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout03_front_netvlad
      regime: intra
      sequence: "Roundabout03"
      published: {recall_at_1: 0.379, max_f1: 0.846, auc: 0.899, source: "Table III"}
      table: {block: "HeLiPR", row_group: "NetVLAD", row: "Front view", column: "RB03"}
    - name: helipr_Roundabout01_bev_mean_std
      group: "helipr/Roundabout01"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout01_bev_mean_std
      regime: intra
      sequence: "Roundabout01"
      published: {recall_at_1: 0.739, max_f1: 0.980, auc: 0.993, source: "Table III"}
      table: {block: "HeLiPR", row_group: "Mean+Std", row: "BEV", column: "RB01"}
    - name: helipr_Roundabout02_bev_mean_std
      group: "helipr/Roundabout02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout02_bev_mean_std
      regime: intra
      sequence: "Roundabout02"
      published: {recall_at_1: 0.169, max_f1: 0.776, auc: 0.802, source: "Table III"}
      table: {block: "HeLiPR", row_group: "Mean+Std", row: "BEV", column: "RB02"}
    - name: helipr_Roundabout03_bev_mean_std
      group: "helipr/Roundabout03"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout03_bev_mean_std
      regime: intra
      sequence: "Roundabout03"
      published: {recall_at_1: 0.425, max_f1: 0.922, auc: 0.970, source: "Table III"}
      table: {block: "HeLiPR", row_group: "Mean+Std", row: "BEV", column: "RB03"}
    - name: helipr_Roundabout01_polar_mean_std
      group: "helipr/Roundabout01"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout01_polar_mean_std
      regime: intra
      sequence: "Roundabout01"
      published: {recall_at_1: 0.753, max_f1: 0.987, auc: 0.997, source: "Table III"}
      table: {block: "HeLiPR", row_group: "Mean+Std", row: "Polar", column: "RB01"}
    - name: helipr_Roundabout02_polar_mean_std
      group: "helipr/Roundabout02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout02_polar_mean_std
      regime: intra
      sequence: "Roundabout02"
      published: {recall_at_1: 0.131, max_f1: 0.905, auc: 0.899, source: "Table III"}
      table: {block: "HeLiPR", row_group: "Mean+Std", row: "Polar", column: "RB02"}
    - name: helipr_Roundabout03_polar_mean_std
      group: "helipr/Roundabout03"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout03_polar_mean_std
      regime: intra
      sequence: "Roundabout03"
      published: {recall_at_1: 0.463, max_f1: 0.946, auc: 0.983, source: "Table III"}
      table: {block: "HeLiPR", row_group: "Mean+Std", row: "Polar", column: "RB03"}
    - name: helipr_Roundabout01_range_mean_std
      group: "helipr/Roundabout01"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout01_range_mean_std
      regime: intra
      sequence: "Roundabout01"
      published: {recall_at_1: 0.725, max_f1: 0.949, auc: 0.985, source: "Table III"}
      table: {block: "HeLiPR", row_group: "Mean+Std", row: "Range", column: "RB01"}
    - name: helipr_Roundabout02_range_mean_std
      group: "helipr/Roundabout02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout02_range_mean_std
      regime: intra
      sequence: "Roundabout02"
      published: {recall_at_1: 0.145, max_f1: 0.818, auc: 0.878, source: "Table III"}
      table: {block: "HeLiPR", row_group: "Mean+Std", row: "Range", column: "RB02"}
    - name: helipr_Roundabout03_range_mean_std
      group: "helipr/Roundabout03"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout03_range_mean_std
      regime: intra
      sequence: "Roundabout03"
      published: {recall_at_1: 0.438, max_f1: 0.911, auc: 0.968, source: "Table III"}
      table: {block: "HeLiPR", row_group: "Mean+Std", row: "Range", column: "RB03"}
    - name: helipr_Roundabout01_front_mean_std
      group: "helipr/Roundabout01"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout01_front_mean_std
      regime: intra
      sequence: "Roundabout01"
      published: {recall_at_1: 0.322, max_f1: 0.529, auc: 0.268, source: "Table III"}
      table: {block: "HeLiPR", row_group: "Mean+Std", row: "Front view", column: "RB01"}
    - name: helipr_Roundabout02_front_mean_std
      group: "helipr/Roundabout02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout02_front_mean_std
      regime: intra
      sequence: "Roundabout02"
      published: {recall_at_1: 0.101, max_f1: 0.975, auc: 0.979, source: "Table III"}
      table: {block: "HeLiPR", row_group: "Mean+Std", row: "Front view", column: "RB02"}
    - name: helipr_Roundabout03_front_mean_std
      group: "helipr/Roundabout03"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout03_front_mean_std
      regime: intra
      sequence: "Roundabout03"
      published: {recall_at_1: 0.361, max_f1: 0.819, auc: 0.876, source: "Table III"}
      table: {block: "HeLiPR", row_group: "Mean+Std", row: "Front view", column: "RB03"}
    # The Scan Context baseline (describer: scan_context), computed by this evaluator on the
    # same frames; the paper gives no numbers for it.
    - name: kitti_02_scan_context
      group: "kitti/02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_02_scan_context
      regime: intra
      sequence: "02"
      table: {block: "KITTI", row_group: "Baseline", row: "Scan Context", column: "02"}
    - name: kitti_05_scan_context
      group: "kitti/05"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_05_scan_context
      regime: intra
      sequence: "05"
      table: {block: "KITTI", row_group: "Baseline", row: "Scan Context", column: "05"}
    - name: kitti_06_scan_context
      group: "kitti/06"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_06_scan_context
      regime: intra
      sequence: "06"
      table: {block: "KITTI", row_group: "Baseline", row: "Scan Context", column: "06"}
    - name: nclt_2012-02-04_scan_context
      group: "nclt/2012-02-04"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-02-04_scan_context
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_scan_context
      regime: inter
      sequence: "2012-02-04"
      table: {block: "NCLT", row_group: "Baseline", row: "Scan Context", column: "2012-02-04"}
    - name: nclt_2012-06-15_scan_context
      group: "nclt/2012-06-15"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-06-15_scan_context
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_scan_context
      regime: inter
      sequence: "2012-06-15"
      table: {block: "NCLT", row_group: "Baseline", row: "Scan Context", column: "2012-06-15"}
    - name: nclt_2013-02-23_scan_context
      group: "nclt/2013-02-23"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2013-02-23_scan_context
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_scan_context
      regime: inter
      sequence: "2013-02-23"
      table: {block: "NCLT", row_group: "Baseline", row: "Scan Context", column: "2013-02-23"}
    - name: helipr_Roundabout01_scan_context
      group: "helipr/Roundabout01"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout01_scan_context
      regime: intra
      sequence: "Roundabout01"
      table: {block: "HeLiPR", row_group: "Baseline", row: "Scan Context", column: "RB01"}
    - name: helipr_Roundabout02_scan_context
      group: "helipr/Roundabout02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout02_scan_context
      regime: intra
      sequence: "Roundabout02"
      table: {block: "HeLiPR", row_group: "Baseline", row: "Scan Context", column: "RB02"}
    - name: helipr_Roundabout03_scan_context
      group: "helipr/Roundabout03"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout03_scan_context
      regime: intra
      sequence: "Roundabout03"
      table: {block: "HeLiPR", row_group: "Baseline", row: "Scan Context", column: "RB03"}
