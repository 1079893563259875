// Where a benchmark step's time goes, op by op: ATen's (legacy) profiler records every operator
// call between start() and stop() (over every start/stop pair, so the profiled steps need not be
// consecutive); the report ranks operators by self time (time not spent in nested operators), per
// step. Used by `motif bench --profile`.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace motif::bench {

struct OpTime {
  std::string name;      // ATen operator, e.g. aten::mm, or an autograd node, e.g. MmBackward0
  int64_t calls = 0;     // over the profiled steps
  double self_us = 0;    // time in the op itself, nested operators excluded
};

class OpProfile {
 public:
  void start();  // profiles this thread and the threads it launches
  void stop();   // adds the events to the earlier pairs'; ops sorted by self time, largest first
  const std::vector<OpTime>& ops() const { return ops_; }
  // Markdown table of the top `rows` ops: calls/step, self ms/step, share of all self time.
  std::string table(int64_t steps, int rows = 20) const;
  // The same, per operator and input shapes (which call of an operator is slow).
  std::string shapes_table(int64_t steps, int rows = 25) const;

 private:
  static std::string table_of(const std::vector<OpTime>& ops, int64_t steps, int rows);
  bool running_ = false;
  std::map<std::string, OpTime> by_name_, by_call_;  // over every start/stop pair
  std::vector<OpTime> ops_, calls_;
};

}  // namespace motif::bench
