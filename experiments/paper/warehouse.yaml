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
    - name: warehouse_warehouse01_polar_netvlad
      group: "warehouse"
      bank: ${LIDARPR_BANKS:-outputs/banks}/warehouse_warehouse01_polar_netvlad
      regime: intra
      sequence: "warehouse01"
    - name: warehouse_warehouse01_range_netvlad
      group: "warehouse"
      bank: ${LIDARPR_BANKS:-outputs/banks}/warehouse_warehouse01_range_netvlad
      regime: intra
      sequence: "warehouse01"
    - name: warehouse_warehouse01_front_netvlad
      group: "warehouse"
      bank: ${LIDARPR_BANKS:-outputs/banks}/warehouse_warehouse01_front_netvlad
      regime: intra
      sequence: "warehouse01"
    - name: warehouse_warehouse01_bev_mean_std
      group: "warehouse"
      bank: ${LIDARPR_BANKS:-outputs/banks}/warehouse_warehouse01_bev_mean_std
      regime: intra
      sequence: "warehouse01"
    - name: warehouse_warehouse01_polar_mean_std
      group: "warehouse"
      bank: ${LIDARPR_BANKS:-outputs/banks}/warehouse_warehouse01_polar_mean_std
      regime: intra
      sequence: "warehouse01"
    - name: warehouse_warehouse01_range_mean_std
      group: "warehouse"
      bank: ${LIDARPR_BANKS:-outputs/banks}/warehouse_warehouse01_range_mean_std
      regime: intra
      sequence: "warehouse01"
    - name: warehouse_warehouse01_front_mean_std
      group: "warehouse"
      bank: ${LIDARPR_BANKS:-outputs/banks}/warehouse_warehouse01_front_mean_std
      regime: intra
      sequence: "warehouse01"
