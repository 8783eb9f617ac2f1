# Paper, WAREHOUSE table: 4 projections x 2 heads on the warehouse recordings (generic
# reader: PCD scans + TUM poses), intra-sequence with the first 3/4 as database.
#   lidarpr eval-batch experiments/paper/warehouse.yaml
base: ../../configs/datasets/warehouse.yaml
experiment: warehouse
eval:
  batch:
    - name: warehouse_warehouse01_bev_netvlad
      group: "warehouse"
      bank: ${LIDARPR_BANKS:-outputs/banks}/warehouse_warehouse01_bev_netvlad
      regime: intra
      sequence: "warehouse01"
      published: {recall_at_1: 0.772, max_f1: 0.879, auc: 0.948, source: "WAREHOUSE table"}
      table: {block: "WAREHOUSE", row_group: "NetVLAD", row: "BEV", column: "S1"}
    - name: warehouse_warehouse01_polar_netvlad
      group: "warehouse"
      bank: ${LIDARPR_BANKS:-outputs/banks}/warehouse_warehouse01_polar_netvlad
      regime: intra
      sequence: "warehouse01"
      published: {recall_at_1: 0.808, max_f1: 0.906, auc: 0.962, source: "WAREHOUSE table"}
      table: {block: "WAREHOUSE", row_group: "NetVLAD", row: "Polar", column: "S1"}
    - name: warehouse_warehouse01_range_netvlad
      group: "warehouse"
      bank: ${LIDARPR_BANKS:-outputs/banks}/warehouse_warehouse01_range_netvlad
      regime: intra
      sequence: "warehouse01"
      published: {recall_at_1: 0.805, max_f1: 0.889, auc: 0.946, source: "WAREHOUSE table"}
      table: {block: "WAREHOUSE", row_group: "NetVLAD", row: "Range", column: "S1"}
    - name: warehouse_warehouse01_front_netvlad
      group: "warehouse"
      bank: ${LIDARPR_BANKS:-outputs/banks}/warehouse_warehouse01_front_netvlad
      regime: intra
      sequence: "warehouse01"
      published: {recall_at_1: 0.803, max_f1: 0.895, auc: 0.959, source: "WAREHOUSE table"}
      table: {block: "WAREHOUSE", row_group: "NetVLAD", row: "Front view", column: "S1"}
    - name: warehouse_warehouse01_bev_mean_std
      group: "warehouse"
      bank: ${LIDARPR_BANKS:-outputs/banks}/warehouse_warehouse01_bev_mean_std
      regime: intra
      sequence: "warehouse01"
      published: {recall_at_1: 0.713, max_f1: 0.835, auc: 0.902, source: "WAREHOUSE table"}
      table: {block: "WAREHOUSE", row_group: "Mean+Std", row: "BEV", column: "S1"}
    - name: warehouse_warehouse01_polar_mean_std
      group: "warehouse"
      bank: ${LIDARPR_BANKS:-outputs/banks}/warehouse_warehouse01_polar_mean_std
      regime: intra
      sequence: "warehouse01"
      published: {recall_at_1: 0.834, max_f1: 0.930, auc: 0.968, source: "WAREHOUSE table"}
      table: {block: "WAREHOUSE", row_group: "Mean+Std", row: "Polar", column: "S1"}
    - name: warehouse_warehouse01_range_mean_std
      group: "warehouse"
      bank: ${LIDARPR_BANKS:-outputs/banks}/warehouse_warehouse01_range_mean_std
      regime: intra
      sequence: "warehouse01"
      published: {recall_at_1: 0.771, max_f1: 0.870, auc: 0.949, source: "WAREHOUSE table"}
      table: {block: "WAREHOUSE", row_group: "Mean+Std", row: "Range", column: "S1"}
    - name: warehouse_warehouse01_front_mean_std
      group: "warehouse"
      bank: ${LIDARPR_BANKS:-outputs/banks}/warehouse_warehouse01_front_mean_std
      regime: intra
      sequence: "warehouse01"
      published: {recall_at_1: 0.718, max_f1: 0.844, auc: 0.934, source: "WAREHOUSE table"}
      table: {block: "WAREHOUSE", row_group: "Mean+Std", row: "Front view", column: "S1"}
    # The Scan Context baseline (describer: scan_context); the paper gives no numbers for it.
    - name: warehouse_warehouse01_scan_context
      group: "warehouse"
      bank: ${LIDARPR_BANKS:-outputs/banks}/warehouse_warehouse01_scan_context
      regime: intra
      sequence: "warehouse01"
      table: {block: "WAREHOUSE", row_group: "Baseline", row: "Scan Context", column: "S1"}
