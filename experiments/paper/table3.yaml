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
    - name: kitti_05_bev_netvlad
      group: "kitti/05"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_05_bev_netvlad
      regime: intra
      sequence: "05"
      published: {recall_at_1: 0.949, max_f1: 0.981, auc: 0.995, source: "Table III"}
    - name: kitti_06_bev_netvlad
      group: "kitti/06"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_06_bev_netvlad
      regime: intra
      sequence: "06"
      published: {recall_at_1: 0.97, max_f1: 0.98, auc: 0.979, source: "Table III"}
    - name: kitti_02_polar_netvlad
      group: "kitti/02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_02_polar_netvlad
      regime: intra
      sequence: "02"
      published: {recall_at_1: 0.927, max_f1: 0.956, auc: 0.985, source: "Table III"}
    - name: kitti_05_polar_netvlad
      group: "kitti/05"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_05_polar_netvlad
      regime: intra
      sequence: "05"
      published: {recall_at_1: 0.967, max_f1: 0.986, auc: 0.997, source: "Table III"}
    - name: kitti_06_polar_netvlad
      group: "kitti/06"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_06_polar_netvlad
      regime: intra
      sequence: "06"
      published: {recall_at_1: 1.0, max_f1: 0.995, auc: 0.985, source: "Table III"}
    - name: kitti_02_range_netvlad
      group: "kitti/02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_02_range_netvlad
      regime: intra
      sequence: "02"
    - name: kitti_05_range_netvlad
      group: "kitti/05"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_05_range_netvlad
      regime: intra
      sequence: "05"
    - name: kitti_06_range_netvlad
      group: "kitti/06"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_06_range_netvlad
      regime: intra
      sequence: "06"
    - name: kitti_02_front_netvlad
      group: "kitti/02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_02_front_netvlad
      regime: intra
      sequence: "02"
    - name: kitti_05_front_netvlad
      group: "kitti/05"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_05_front_netvlad
      regime: intra
      sequence: "05"
    - name: kitti_06_front_netvlad
      group: "kitti/06"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_06_front_netvlad
      regime: intra
      sequence: "06"
    - name: kitti_02_bev_mean_std
      group: "kitti/02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_02_bev_mean_std
      regime: intra
      sequence: "02"
    - name: kitti_05_bev_mean_std
      group: "kitti/05"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_05_bev_mean_std
      regime: intra
      sequence: "05"
    - name: kitti_06_bev_mean_std
      group: "kitti/06"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_06_bev_mean_std
      regime: intra
      sequence: "06"
    - name: kitti_02_polar_mean_std
      group: "kitti/02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_02_polar_mean_std
      regime: intra
      sequence: "02"
    - name: kitti_05_polar_mean_std
      group: "kitti/05"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_05_polar_mean_std
      regime: intra
      sequence: "05"
    - name: kitti_06_polar_mean_std
      group: "kitti/06"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_06_polar_mean_std
      regime: intra
      sequence: "06"
    - name: kitti_02_range_mean_std
      group: "kitti/02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_02_range_mean_std
      regime: intra
      sequence: "02"
    - name: kitti_05_range_mean_std
      group: "kitti/05"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_05_range_mean_std
      regime: intra
      sequence: "05"
    - name: kitti_06_range_mean_std
      group: "kitti/06"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_06_range_mean_std
      regime: intra
      sequence: "06"
    - name: kitti_02_front_mean_std
      group: "kitti/02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_02_front_mean_std
      regime: intra
      sequence: "02"
    - name: kitti_05_front_mean_std
      group: "kitti/05"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_05_front_mean_std
      regime: intra
      sequence: "05"
    - name: kitti_06_front_mean_std
      group: "kitti/06"
      bank: ${LIDARPR_BANKS:-outputs/banks}/kitti_06_front_mean_std
      regime: intra
      sequence: "06"
    - name: nclt_2012-02-04_bev_netvlad
      group: "nclt/2012-02-04"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-02-04_bev_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_bev_netvlad
      regime: inter
      sequence: "2012-02-04"
    - name: nclt_2012-06-15_bev_netvlad
      group: "nclt/2012-06-15"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-06-15_bev_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_bev_netvlad
      regime: inter
      sequence: "2012-06-15"
    - name: nclt_2013-02-23_bev_netvlad
      group: "nclt/2013-02-23"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2013-02-23_bev_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_bev_netvlad
      regime: inter
      sequence: "2013-02-23"
    - name: nclt_2012-02-04_polar_netvlad
      group: "nclt/2012-02-04"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-02-04_polar_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_polar_netvlad
      regime: inter
      sequence: "2012-02-04"
      published: {recall_at_1: 0.779, max_f1: 0.876, auc: 0.868, source: "Table III"}
    - name: nclt_2012-06-15_polar_netvlad
      group: "nclt/2012-06-15"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-06-15_polar_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_polar_netvlad
      regime: inter
      sequence: "2012-06-15"
      published: {recall_at_1: 0.761, max_f1: 0.867, auc: 0.874, source: "Table III"}
    - name: nclt_2013-02-23_polar_netvlad
      group: "nclt/2013-02-23"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2013-02-23_polar_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_polar_netvlad
      regime: inter
      sequence: "2013-02-23"
      published: {recall_at_1: 0.52, max_f1: 0.689, auc: 0.652, source: "Table III"}
    - name: nclt_2012-02-04_range_netvlad
      group: "nclt/2012-02-04"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-02-04_range_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_range_netvlad
      regime: inter
      sequence: "2012-02-04"
    - name: nclt_2012-06-15_range_netvlad
      group: "nclt/2012-06-15"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-06-15_range_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_range_netvlad
      regime: inter
      sequence: "2012-06-15"
    - name: nclt_2013-02-23_range_netvlad
      group: "nclt/2013-02-23"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2013-02-23_range_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_range_netvlad
      regime: inter
      sequence: "2013-02-23"
    - name: nclt_2012-02-04_front_netvlad
      group: "nclt/2012-02-04"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-02-04_front_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_front_netvlad
      regime: inter
      sequence: "2012-02-04"
    - name: nclt_2012-06-15_front_netvlad
      group: "nclt/2012-06-15"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-06-15_front_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_front_netvlad
      regime: inter
      sequence: "2012-06-15"
    - name: nclt_2013-02-23_front_netvlad
      group: "nclt/2013-02-23"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2013-02-23_front_netvlad
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_front_netvlad
      regime: inter
      sequence: "2013-02-23"
    - name: nclt_2012-02-04_bev_mean_std
      group: "nclt/2012-02-04"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-02-04_bev_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_bev_mean_std
      regime: inter
      sequence: "2012-02-04"
    - name: nclt_2012-06-15_bev_mean_std
      group: "nclt/2012-06-15"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-06-15_bev_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_bev_mean_std
      regime: inter
      sequence: "2012-06-15"
    - name: nclt_2013-02-23_bev_mean_std
      group: "nclt/2013-02-23"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2013-02-23_bev_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_bev_mean_std
      regime: inter
      sequence: "2013-02-23"
    - name: nclt_2012-02-04_polar_mean_std
      group: "nclt/2012-02-04"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-02-04_polar_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_polar_mean_std
      regime: inter
      sequence: "2012-02-04"
    - name: nclt_2012-06-15_polar_mean_std
      group: "nclt/2012-06-15"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-06-15_polar_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_polar_mean_std
      regime: inter
      sequence: "2012-06-15"
    - name: nclt_2013-02-23_polar_mean_std
      group: "nclt/2013-02-23"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2013-02-23_polar_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_polar_mean_std
      regime: inter
      sequence: "2013-02-23"
    - name: nclt_2012-02-04_range_mean_std
      group: "nclt/2012-02-04"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-02-04_range_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_range_mean_std
      regime: inter
      sequence: "2012-02-04"
    - name: nclt_2012-06-15_range_mean_std
      group: "nclt/2012-06-15"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-06-15_range_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_range_mean_std
      regime: inter
      sequence: "2012-06-15"
    - name: nclt_2013-02-23_range_mean_std
      group: "nclt/2013-02-23"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2013-02-23_range_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_range_mean_std
      regime: inter
      sequence: "2013-02-23"
    - name: nclt_2012-02-04_front_mean_std
      group: "nclt/2012-02-04"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-02-04_front_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_front_mean_std
      regime: inter
      sequence: "2012-02-04"
    - name: nclt_2012-06-15_front_mean_std
      group: "nclt/2012-06-15"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-06-15_front_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_front_mean_std
      regime: inter
      sequence: "2012-06-15"
    - name: nclt_2013-02-23_front_mean_std
      group: "nclt/2013-02-23"
      bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2013-02-23_front_mean_std
      database_bank: ${LIDARPR_BANKS:-outputs/banks}/nclt_2012-01-15_front_mean_std
      regime: inter
      sequence: "2013-02-23"
    - name: helipr_Roundabout01_bev_netvlad
      group: "helipr/Roundabout01"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout01_bev_netvlad
      regime: intra
      sequence: "Roundabout01"
    - name: helipr_Roundabout02_bev_netvlad
      group: "helipr/Roundabout02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout02_bev_netvlad
      regime: intra
      sequence: "Roundabout02"
    - name: helipr_Roundabout03_bev_netvlad
      group: "helipr/Roundabout03"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout03_bev_netvlad
      regime: intra
      sequence: "Roundabout03"
    - name: helipr_Roundabout01_polar_netvlad
      group: "helipr/Roundabout01"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout01_polar_netvlad
      regime: intra
      sequence: "Roundabout01"
    - name: helipr_Roundabout02_polar_netvlad
      group: "helipr/Roundabout02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout02_polar_netvlad
      regime: intra
      sequence: "Roundabout02"
    - name: helipr_Roundabout03_polar_netvlad
      group: "helipr/Roundabout03"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout03_polar_netvlad
      regime: intra
      sequence: "Roundabout03"
    - name: helipr_Roundabout01_range_netvlad
      group: "helipr/Roundabout01"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout01_range_netvlad
      regime: intra
      sequence: "Roundabout01"
    - name: helipr_Roundabout02_range_netvlad
      group: "helipr/Roundabout02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout02_range_netvlad
      regime: intra
      sequence: "Roundabout02"
    - name: helipr_Roundabout03_range_netvlad
      group: "helipr/Roundabout03"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout03_range_netvlad
      regime: intra
      sequence: "Roundabout03"
    - name: helipr_Roundabout01_front_netvlad
      group: "helipr/Roundabout01"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout01_front_netvlad
      regime: intra
      sequence: "Roundabout01"
    - name: helipr_Roundabout02_front_netvlad
      group: "helipr/Roundabout02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout02_front_netvlad
      regime: intra
      sequence: "Roundabout02"
    - name: helipr_Roundabout03_front_netvlad
      group: "helipr/Roundabout03"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout03_front_netvlad
      regime: intra
      sequence: "Roundabout03"
    - name: helipr_Roundabout01_bev_mean_std
      group: "helipr/Roundabout01"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout01_bev_mean_std
      regime: intra
      sequence: "Roundabout01"
    - name: helipr_Roundabout02_bev_mean_std
      group: "helipr/Roundabout02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout02_bev_mean_std
      regime: intra
      sequence: "Roundabout02"
    - name: helipr_Roundabout03_bev_mean_std
      group: "helipr/Roundabout03"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout03_bev_mean_std
      regime: intra
      sequence: "Roundabout03"
    - name: helipr_Roundabout01_polar_mean_std
      group: "helipr/Roundabout01"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout01_polar_mean_std
      regime: intra
      sequence: "Roundabout01"
    - name: helipr_Roundabout02_polar_mean_std
      group: "helipr/Roundabout02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout02_polar_mean_std
      regime: intra
      sequence: "Roundabout02"
    - name: helipr_Roundabout03_polar_mean_std
      group: "helipr/Roundabout03"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout03_polar_mean_std
      regime: intra
      sequence: "Roundabout03"
    - name: helipr_Roundabout01_range_mean_std
      group: "helipr/Roundabout01"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout01_range_mean_std
      regime: intra
      sequence: "Roundabout01"
    - name: helipr_Roundabout02_range_mean_std
      group: "helipr/Roundabout02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout02_range_mean_std
      regime: intra
      sequence: "Roundabout02"
    - name: helipr_Roundabout03_range_mean_std
      group: "helipr/Roundabout03"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout03_range_mean_std
      regime: intra
      sequence: "Roundabout03"
    - name: helipr_Roundabout01_front_mean_std
      group: "helipr/Roundabout01"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout01_front_mean_std
      regime: intra
      sequence: "Roundabout01"
    - name: helipr_Roundabout02_front_mean_std
      group: "helipr/Roundabout02"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout02_front_mean_std
      regime: intra
      sequence: "Roundabout02"
    - name: helipr_Roundabout03_front_mean_std
      group: "helipr/Roundabout03"
      bank: ${LIDARPR_BANKS:-outputs/banks}/helipr_Roundabout03_front_mean_std
      regime: intra
      sequence: "Roundabout03"
