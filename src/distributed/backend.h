#pragma once
/// \file
/// Which collectives a data-parallel run uses (YAML `train.distributed.backend`), apart from
/// process_group.h so that the trainer's config and its binding include no c10d wrapper.

#include "core/enum_names.h"

namespace lidarpr::distributed {

/// auto = NCCL for CUDA devices, Gloo for the CPU.
enum class Backend { kAuto, kGloo, kNccl };

inline const EnumNames<Backend>& backend_names() {
  static const EnumNames<Backend> names{
      {Backend::kAuto, "auto"}, {Backend::kGloo, "gloo"}, {Backend::kNccl, "nccl"}};
  return names;
}

}  // namespace lidarpr::distributed
