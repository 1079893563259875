#include "train/schedule.h"

#include <algorithm>
#include <cmath>

namespace motif::train {

int64_t warmup_steps(double warmup_ratio, int64_t total_steps) {
  return static_cast<int64_t>(std::ceil(warmup_ratio * static_cast<double>(total_steps)));
}

double lr_multiplier(ScheduleKind schedule, int64_t step, int64_t total_steps, double warmup_ratio) {
  const int64_t warmup = warmup_steps(warmup_ratio, total_steps);
  if (step < warmup) return static_cast<double>(step) / static_cast<double>(std::max<int64_t>(1, warmup));
  if (schedule == ScheduleKind::kConstant) return 1.0;
  const double progress = static_cast<double>(step - warmup) /
                          static_cast<double>(std::max<int64_t>(1, total_steps - warmup));
  return std::max(0.0, 0.5 * (1.0 + std::cos(M_PI * progress)));
}

}  // namespace motif::train
