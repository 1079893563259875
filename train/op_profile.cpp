#include "train/op_profile.h"

#include <torch/csrc/autograd/profiler_legacy.h>
#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <unordered_map>

#include "common/error.h"

namespace motif::train {

namespace legacy = torch::autograd::profiler;

void OpProfile::start() {
  MOTIF_CHECK(!running_, "OpProfile::start: already running");
  legacy::enableProfilerLegacy(torch::profiler::impl::ProfilerConfig(torch::profiler::impl::ProfilerState::CPU));
  running_ = true;
}

void OpProfile::stop() {
  MOTIF_CHECK(running_, "OpProfile::stop: not running");
  running_ = false;
  const auto lists = legacy::disableProfilerLegacy();
  std::map<std::string, OpTime> by_name;
  for (const auto& events : lists) {
    // Per thread, pushes and pops nest; a pop carries the handle of its push.
    struct Open {
      const legacy::LegacyEvent* push;
      double child_us;
    };
    std::vector<Open> stack;
    std::unordered_map<uint64_t, size_t> depth_of_handle;
    for (const auto& e : events) {
      if (e.kind() == legacy::EventKind::PushRange) {
        stack.push_back({&e, 0.0});
      } else if (e.kind() == legacy::EventKind::PopRange) {
        // Find the matching push (normally the top of the stack).
        auto it = std::find_if(stack.rbegin(), stack.rend(),
                               [&](const Open& o) { return o.push->handle() == e.handle(); });
        if (it == stack.rend()) continue;
        const size_t index = static_cast<size_t>(std::distance(it, stack.rend())) - 1;
        const Open open = stack[index];
        stack.resize(index);
        const double elapsed = open.push->cpuElapsedUs(e);
        auto& op = by_name[open.push->name()];
        op.name = open.push->name();
        op.calls += 1;
        op.self_us += std::max(0.0, elapsed - open.child_us);
        if (stack.empty()) {
          op.total_us += elapsed;
        } else {
          stack.back().child_us += elapsed;
        }
      }
    }
  }
  ops_.clear();
  for (auto& [name, op] : by_name) ops_.push_back(op);
  std::sort(ops_.begin(), ops_.end(), [](const OpTime& a, const OpTime& b) { return a.self_us > b.self_us; });
}

std::string OpProfile::table(int64_t steps, int rows) const {
  double all = 0;
  for (const auto& op : ops_) all += op.self_us;
  const double n = static_cast<double>(std::max<int64_t>(steps, 1));
  std::string out = "| op | calls/step | self ms/step | share of self time |\n| :--- | ---: | ---: | ---: |\n";
  for (size_t i = 0; i < ops_.size() && static_cast<int>(i) < rows; ++i) {
    const auto& op = ops_[i];
    out += fmt::format("| {} | {:.1f} | {:.2f} | {:.1f}% |\n", op.name, static_cast<double>(op.calls) / n,
                       op.self_us / n / 1e3, all > 0 ? 100 * op.self_us / all : 0.0);
  }
  out += fmt::format("| (all ops) | | {:.2f} | 100% |\n", all / n / 1e3);
  return out;
}

}  // namespace motif::train
