#pragma once
/// \file
/// Learning-rate factor per optimiser step: linear warm-up, then constant, cosine or
/// step decay. Both AdamW groups are scaled by the same factor. Torch-free.

#include <cstdint>

#include "train/train_config.h"

namespace lidarpr::train {

/// Factor for optimiser step `step` (0-based) of `total_steps`, during epoch `epoch`.
double lr_factor(const ScheduleConfig& config, std::int64_t step, std::int64_t total_steps,
                 int epoch);

}  // namespace lidarpr::train
