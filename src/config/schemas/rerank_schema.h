#pragma once
/// \file
/// YAML binding of the column-shift re-ranking of a place model's candidates (section
/// `rerank`, projection/column_alignment.h).

#include "config/schema.h"
#include "projection/column_alignment.h"

namespace lidarpr::config {

template <>
struct SchemaOf<projection::ColumnRerankConfig> {
  static void describe(Fields<projection::ColumnRerankConfig>& f) {
    using C = projection::ColumnRerankConfig;
    f.add("enabled", &C::enabled,
          "`lidarpr export` / `eval`: banks of a range or polar model carry each frame's column "
          "signature, and evaluation re-ranks the nearest descriptors by the column-aligned "
          "distance (a yaw search on the image's columns)");
    f.add("sectors", &C::sectors, "azimuth sectors of the signature (at most the image's width)")
        .range(1, 3600);
    f.add("bands", &C::bands, "row bands per sector (at most the image's height)").range(1, 1000);
    f.add("candidates", &C::candidates, "nearest descriptors re-ranked per query").min(1);
  }
};

}  // namespace lidarpr::config
