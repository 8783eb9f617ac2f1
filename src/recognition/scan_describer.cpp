#include "recognition/scan_describer.h"

#include "core/error.h"

namespace lidarpr::recognition {

PlaceComparison ScanDescriber::compare(const float*, const float*) const {
  fail("the describer {} keeps no re-ranking rows: its descriptors' distance ranks its places",
       identity().name);
}

}  // namespace lidarpr::recognition
