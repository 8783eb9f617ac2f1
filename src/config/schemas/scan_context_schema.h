#pragma once
/// \file
/// YAML binding of the Scan Context baseline's settings (section `scan_context`). The
/// defaults are those of the authors' implementation (gisbi-kim/scancontext, SCManager:
/// PC_NUM_RING, PC_NUM_SECTOR, PC_MAX_RADIUS, LIDAR_HEIGHT, SEARCH_RATIO,
/// NUM_CANDIDATES_FROM_TREE), which follows the IROS 2018 paper.

#include "config/schema.h"
#include "scancontext/scan_context_config.h"

namespace lidarpr::config {

template <>
struct SchemaOf<scancontext::ScanContextConfig> {
  static void describe(Fields<scancontext::ScanContextConfig>& f) {
    using C = scancontext::ScanContextConfig;
    f.add("rings", &C::rings, "radial bins (PC_NUM_RING; the paper: 20)").range(1, 1000);
    f.add("sectors", &C::sectors, "angular bins (PC_NUM_SECTOR; the paper: 60)").range(1, 3600);
    f.add("max_radius_m", &C::max_radius_m, "points farther are dropped [m] (PC_MAX_RADIUS: 80)")
        .greater_than(0.0);
    f.add("lidar_height_m", &C::lidar_height_m,
          "added to every z so that heights are positive [m] (LIDAR_HEIGHT: 2.0)");
    f.add("search_ratio", &C::search_ratio,
          "share of the sectors searched around the sector-key alignment (SEARCH_RATIO: 0.1)")
        .range(0.0, 1.0);
    f.add("candidates", &C::candidates,
          "ring-key candidates re-ranked by the Scan Context distance (NUM_CANDIDATES_FROM_TREE: "
          "10)")
        .min(1);
  }
};

}  // namespace lidarpr::config
