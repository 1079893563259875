// lr_multiplier / warmup_steps against hand-computed values (HF get_cosine_schedule_with_warmup).
#include <gtest/gtest.h>

#include <cmath>

#include "train/schedule.h"

namespace motif::train {
namespace {

TEST(Schedule, WarmupIsCeilOfThreePercent) {
  EXPECT_EQ(warmup_steps(0.03, 100), 3);   // exactly 3
  EXPECT_EQ(warmup_steps(0.03, 104), 4);   // 3.12 -> 4
  EXPECT_EQ(warmup_steps(0.03, 34), 2);    // 1.02 -> 2
  EXPECT_EQ(warmup_steps(0.03, 10), 1);    // 0.3  -> 1
  EXPECT_EQ(warmup_steps(0.03, 1000), 30);
  EXPECT_EQ(warmup_steps(0.0, 1000), 0);
}

// total 104: warmup 4 steps (0, 1/4, 2/4, 3/4), then cosine over the remaining 100 steps:
// progress p = (step - 4) / 100, multiplier 0.5 (1 + cos(pi p)).
TEST(Schedule, CosineRampsLinearlyFromZeroThenDecaysToZero) {
  const int64_t total = 104;
  EXPECT_DOUBLE_EQ(lr_multiplier(ScheduleKind::kCosine, 0, total, 0.03), 0.0);
  EXPECT_DOUBLE_EQ(lr_multiplier(ScheduleKind::kCosine, 1, total, 0.03), 0.25);
  EXPECT_DOUBLE_EQ(lr_multiplier(ScheduleKind::kCosine, 2, total, 0.03), 0.5);
  EXPECT_DOUBLE_EQ(lr_multiplier(ScheduleKind::kCosine, 3, total, 0.03), 0.75);
  EXPECT_DOUBLE_EQ(lr_multiplier(ScheduleKind::kCosine, 4, total, 0.03), 1.0);                   // p = 0
  EXPECT_NEAR(lr_multiplier(ScheduleKind::kCosine, 29, total, 0.03), 0.8535533905932737, 1e-12);  // p = 1/4
  EXPECT_NEAR(lr_multiplier(ScheduleKind::kCosine, 54, total, 0.03), 0.5, 1e-12);                 // p = 1/2
  EXPECT_NEAR(lr_multiplier(ScheduleKind::kCosine, 79, total, 0.03), 0.1464466094067262, 1e-12);  // p = 3/4
  EXPECT_NEAR(lr_multiplier(ScheduleKind::kCosine, 103, total, 0.03), 0.5 * (1 + std::cos(M_PI * 0.99)), 1e-12);
  EXPECT_NEAR(lr_multiplier(ScheduleKind::kCosine, 104, total, 0.03), 0.0, 1e-12);                // p = 1: the end
  // Monotone decay after the warmup.
  for (int64_t s = 5; s <= total; ++s) {
    EXPECT_LT(lr_multiplier(ScheduleKind::kCosine, s, total, 0.03), lr_multiplier(ScheduleKind::kCosine, s - 1, total, 0.03)) << s;
  }
}

TEST(Schedule, ConstantKeepsTheWarmupThenStaysAtOne) {
  const int64_t total = 104;
  EXPECT_DOUBLE_EQ(lr_multiplier(ScheduleKind::kConstant, 0, total, 0.03), 0.0);
  EXPECT_DOUBLE_EQ(lr_multiplier(ScheduleKind::kConstant, 2, total, 0.03), 0.5);
  EXPECT_DOUBLE_EQ(lr_multiplier(ScheduleKind::kConstant, 4, total, 0.03), 1.0);
  EXPECT_DOUBLE_EQ(lr_multiplier(ScheduleKind::kConstant, 54, total, 0.03), 1.0);
  EXPECT_DOUBLE_EQ(lr_multiplier(ScheduleKind::kConstant, 103, total, 0.03), 1.0);
  // Without warmup the very first step already runs at the full rate.
  EXPECT_DOUBLE_EQ(lr_multiplier(ScheduleKind::kConstant, 0, total, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(lr_multiplier(ScheduleKind::kCosine, 0, total, 0.0), 1.0);
}

}  // namespace
}  // namespace motif::train
