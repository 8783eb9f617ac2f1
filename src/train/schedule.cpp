#include "train/schedule.h"

#include <algorithm>
#include <cmath>

namespace lidarpr::train {

double lr_factor(const ScheduleConfig& config, std::int64_t step, std::int64_t total_steps,
                 int epoch) {
  const double warm = config.warmup_steps > 0 && step < config.warmup_steps
                          ? static_cast<double>(step + 1) / static_cast<double>(config.warmup_steps)
                          : 1.0;
  double decay = 1.0;
  switch (config.type) {
    case ScheduleType::kConstant:
      break;
    case ScheduleType::kCosine: {
      const std::int64_t span = std::max<std::int64_t>(1, total_steps - config.warmup_steps - 1);
      const double t = std::clamp(
          static_cast<double>(step - config.warmup_steps) / static_cast<double>(span), 0.0, 1.0);
      decay = config.min_factor + (1.0 - config.min_factor) * 0.5 * (1.0 + std::cos(M_PI * t));
      break;
    }
    case ScheduleType::kStep:
      decay = std::pow(config.gamma, epoch / config.step_epochs);
      break;
  }
  return warm * decay;
}

}  // namespace lidarpr::train
