#include "config/schema.h"

#include "core/error.h"

namespace lidarpr::config {

void throw_if_errors(const Diagnostics& diag) {
  if (diag.errors.empty()) return;
  if (diag.errors.size() == 1) throw Error(diag.errors.front());
  throw Error(fmt::format("{} problems in the configuration:\n  {}", diag.errors.size(),
                          fmt::join(diag.errors, "\n  ")));
}

}  // namespace lidarpr::config
