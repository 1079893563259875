#include "bench/op_profile.h"

#include <torch/csrc/autograd/profiler_legacy.h>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>

#include "common/error.h"

namespace motif::bench {

namespace legacy = torch::autograd::profiler;

namespace {

// [[990, 64], [64, 636]] -> "[990,64] [64,636]"
std::string shapes_text(const std::vector<std::vector<int64_t>>& shapes) {
  std::string out;
  for (const auto& s : shapes) {
    if (!out.empty()) out += " ";
    out += "[" + fmt::format("{}", fmt::join(s, ",")) + "]";
  }
  return out;
}

}  // namespace

void OpProfile::start() {
  MOTIF_CHECK(!running_, "OpProfile::start: already running");
  legacy::enableProfilerLegacy(
      torch::profiler::impl::ProfilerConfig(torch::profiler::impl::ProfilerState::CPU, /*report_input_shapes=*/true));
  running_ = true;
}

void OpProfile::stop() {
  MOTIF_CHECK(running_, "OpProfile::stop: not running");
  running_ = false;
  const auto lists = legacy::disableProfilerLegacy();
  auto &by_name = by_name_, &by_call = by_call_;
  for (const auto& events : lists) {
    // Per thread, pushes and pops nest; a pop carries the handle of its push.
    struct Open {
      const legacy::LegacyEvent* push;
      double child_us;
    };
    std::vector<Open> stack;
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
        const double self_us = std::max(0.0, elapsed - open.child_us);
        const std::string name = open.push->name();
        const std::string call = name + " " + shapes_text(open.push->shapes());
        for (const auto& [map, key] : {std::pair{&by_name, &name}, std::pair{&by_call, &call}}) {
          auto& op = (*map)[*key];
          op.name = *key;
          op.calls += 1;
          op.self_us += self_us;
        }
        if (!stack.empty()) stack.back().child_us += elapsed;
      }
    }
  }
  auto sorted = [](const std::map<std::string, OpTime>& m) {
    std::vector<OpTime> v;
    for (const auto& [name, op] : m) v.push_back(op);
    std::sort(v.begin(), v.end(), [](const OpTime& a, const OpTime& b) { return a.self_us > b.self_us; });
    return v;
  };
  ops_ = sorted(by_name);
  calls_ = sorted(by_call);
}

std::string OpProfile::table(int64_t steps, int rows) const { return table_of(ops_, steps, rows); }

std::string OpProfile::shapes_table(int64_t steps, int rows) const { return table_of(calls_, steps, rows); }

std::string OpProfile::table_of(const std::vector<OpTime>& ops_, int64_t steps, int rows) {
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

}  // namespace motif::bench
