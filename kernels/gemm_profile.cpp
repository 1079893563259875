#include "kernels/gemm_profile.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <mutex>
#include <tuple>

namespace motif::gemm_profile {
namespace {

using Key = std::tuple<int64_t, int64_t, int64_t, bool, bool, bool, bool, int>;

struct Recorder {
  std::atomic<bool> on{false};
  std::mutex mutex;
  std::map<Key, GemmShapeTime> rows;
};

Recorder& recorder() {
  static Recorder r;
  return r;
}

}  // namespace

bool recording() { return recorder().on.load(std::memory_order_relaxed); }

void start() { recorder().on.store(true); }

void stop() { recorder().on.store(false); }

void clear() {
  std::lock_guard<std::mutex> lock(recorder().mutex);
  recorder().rows.clear();
}

void record(const GemmShapeTime& call) {
  auto& r = recorder();
  std::lock_guard<std::mutex> lock(r.mutex);
  auto& row = r.rows[Key{call.m, call.n, call.k, call.trans_a, call.trans_b, call.onednn, call.bf16, call.threads}];
  if (row.calls == 0) row = call, row.calls = 0, row.seconds = 0;
  row.calls += 1;
  row.seconds += call.seconds;
}

std::vector<GemmShapeTime> shapes() {
  auto& r = recorder();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<GemmShapeTime> out;
  for (const auto& [key, row] : r.rows) out.push_back(row);
  std::sort(out.begin(), out.end(), [](const GemmShapeTime& a, const GemmShapeTime& b) { return a.seconds > b.seconds; });
  return out;
}

std::string table(int64_t steps, int rows) {
  const auto all = shapes();
  double seconds = 0, flops = 0;
  for (const auto& s : all) seconds += s.seconds, flops += 2.0 * s.m * s.n * s.k * s.calls;
  const double n = static_cast<double>(std::max<int64_t>(steps, 1));
  std::string out =
      "| [m, k]·[k, n] (ᵀ: transposed operand) | engine, threads | calls/step | ms/step | GFLOP/s | share of GEMM time |\n"
      "| :--- | :--- | ---: | ---: | ---: | ---: |\n";
  for (size_t i = 0; i < all.size() && static_cast<int>(i) < rows; ++i) {
    const auto& s = all[i];
    out += fmt::format("| [{}, {}]{}·[{}, {}]{} | {}, {} | {:.1f} | {:.2f} | {:.0f} | {:.1f}% |\n", s.m, s.k,
                       s.trans_a ? "ᵀ" : "", s.k, s.n, s.trans_b ? "ᵀ" : "", s.bf16 ? "oneDNN bf16" : s.onednn ? "oneDNN" : "BLAS", s.threads,
                       static_cast<double>(s.calls) / n, s.seconds / n * 1e3, s.gflops(),
                       seconds > 0 ? 100 * s.seconds / seconds : 0.0);
  }
  out += fmt::format("| (all {} shapes) | | | {:.2f} | {:.0f} | 100% |\n", all.size(), seconds / n * 1e3,
                     seconds > 0 ? flops / seconds / 1e9 : 0.0);
  return out;
}

}  // namespace motif::gemm_profile
