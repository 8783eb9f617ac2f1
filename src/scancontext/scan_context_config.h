#pragma once
/// \file
/// The settings of Scan Context (YAML `scan_context`; scan_context.h computes it), apart so
/// that the config binding includes them without the descriptor's functions.

namespace lidarpr::scancontext {

/// The parameters, with the original implementation's defaults.
struct ScanContextConfig {
  int rings = 20;               ///< PC_NUM_RING
  int sectors = 60;             ///< PC_NUM_SECTOR
  double max_radius_m = 80.0;   ///< PC_MAX_RADIUS [m]
  double lidar_height_m = 2.0;  ///< LIDAR_HEIGHT [m], added to every z
  double search_ratio = 0.1;    ///< SEARCH_RATIO: share of the sectors searched around s0
  int candidates = 10;          ///< NUM_CANDIDATES_FROM_TREE: ring-key candidates re-ranked
};

}  // namespace lidarpr::scancontext
