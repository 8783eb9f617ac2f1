#pragma once
/// \file
/// YAML binding of the re-ranking of a place model's candidates by their images' layout
/// (section `rerank`, projection/yaw_alignment.h).

#include "config/schema.h"
#include "projection/rerank_config.h"

namespace lidarpr::config {

template <>
struct SchemaOf<projection::RerankConfig> {
  static void describe(Fields<projection::RerankConfig>& f) {
    using C = projection::RerankConfig;
    f.add("enabled", &C::enabled,
          "banks of a place model carry each frame's layout signature (range, polar: columns; "
          "bev: cells) and evaluation and `lidarpr loop` re-rank the nearest descriptors by the "
          "distance aligned over the yaw (a column shift; a rotation search), which gives "
          "candidates their yaw");
    f.add("sectors", &C::sectors,
          "range, polar: azimuth sectors of the signature (at most the image's width)")
        .range(1, 3600);
    f.add("bands", &C::bands, "range, polar: row bands per sector (at most the image's height)")
        .range(1, 1000);
    f.add("cells", &C::cells, "bev: cells along each side of the signature").range(2, 1000);
    f.add("rotations", &C::rotations, "bev: yaws searched, evenly spaced over the turn")
        .range(1, 3600);
    f.add("candidates", &C::candidates, "nearest descriptors re-ranked per query").min(1);
  }
};

}  // namespace lidarpr::config
