#include "core/memory.h"

#include <cstdlib>  // defines __GLIBC__ with glibc

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "core/error.h"

namespace lidarpr {

void retain_freed_memory() {
#if defined(__GLIBC__)
  constexpr int kMmapThreshold = 32 << 20;   // [bytes] the largest value glibc accepts on 64-bit
  constexpr int kTrimThreshold = 256 << 20;  // [bytes]
  // Setting either value also turns off glibc's adaptive thresholds.
  LIDARPR_CHECK(mallopt(M_MMAP_THRESHOLD, kMmapThreshold) == 1,
                "mallopt(M_MMAP_THRESHOLD, {}) failed", kMmapThreshold);
  LIDARPR_CHECK(mallopt(M_TRIM_THRESHOLD, kTrimThreshold) == 1,
                "mallopt(M_TRIM_THRESHOLD, {}) failed", kTrimThreshold);
#endif
}

}  // namespace lidarpr
