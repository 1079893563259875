// Learning-rate multiplier as a pure function of the optimizer step (HF
// get_cosine_schedule_with_warmup): warmup_steps = ceil(ratio · total); linear ramp from 0, then
// 0.5·(1 + cos(π·progress)) down to 0. Step 0 is the first optimizer step.
#pragma once

#include <cstdint>
#include <string>

#include "train/train_config.h"

namespace motif::train {

int64_t warmup_steps(double warmup_ratio, int64_t total_steps);
double lr_multiplier(ScheduleKind schedule, int64_t step, int64_t total_steps, double warmup_ratio);

}  // namespace motif::train
