#pragma once
/// \file
/// The torch device named by `model.device`.

#include <c10/core/Device.h>

#include <string>

namespace lidarpr::model {

/// "auto" -> cuda:0 when this LibTorch sees a CUDA device, else cpu; "cpu"; "cuda" or
/// "cuda:N" (fails with the available device count when there is no such device).
c10::Device resolve_device(const std::string& spec);

}  // namespace lidarpr::model
