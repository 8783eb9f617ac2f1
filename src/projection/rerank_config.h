#pragma once
/// \file
/// The settings of a place model's layout re-ranking (YAML `rerank`; yaw_alignment.h does
/// it), apart so that the config binding includes them without the re-ranking's functions.

namespace lidarpr::projection {

struct ColumnAlignmentConfig;
struct BevRotationConfig;

/// YAML `rerank`: a place model's candidates re-ranked by the aligned distance of their
/// images, as Scan Context re-ranks its ring-key candidates.
struct RerankConfig {
  bool enabled = false;
  int sectors = 60;                       ///< column_shift: azimuth sectors
  int bands = 4;                          ///< column_shift: row bands per sector
  int cells = 16;                         ///< bev_rotation: cells along each side
  int rotations = 36;                     ///< bev_rotation: yaws searched
  int candidates = 10;                    ///< Nearest descriptors re-ranked per query
  ColumnAlignmentConfig columns() const;  ///< The column_shift part (yaw_alignment.cpp)
  BevRotationConfig bev() const;          ///< The bev_rotation part
};

}  // namespace lidarpr::projection
