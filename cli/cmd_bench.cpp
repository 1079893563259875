// motif bench --config FILE [--mode train|score|train,score] [--with-unshared] [--with-reference-kernels]
//             [--without-kernel NAME ...] [--group K]
//             [--no-share] [--steps N] [--shards DIR] [--profile] [--no-bf16-deviation]
//             [--lora-dtype f32|bf16|f32,bf16]
//             [--set k=v ...]
// Times training or scoring steps at a bench config's shapes against this run's GEMM peak.
#include <cstdio>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "bench/bench.h"
#include "cli/commands.h"
#include "cli/huge_page_heap.h"
#include "distributed/process_group.h"
#include "kernels/fused_or_reference.h"

namespace motif::cli {

Action register_bench(CLI::App& app) {
  auto* cmd = app.add_subcommand("bench", "time MotIF train/score steps against the measured GEMM peak");
  struct Args {
    std::string config;
    std::vector<std::string> sets;
    bench::BenchOptions options;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--config", a->config, "bench YAML (configs/bench/medium.yaml, medium-336.yaml)")->required();
  cmd->add_option("--mode", a->options.mode,
                  "train, score, or a comma list (train,score) run in one process with interleaved steps")
      ->default_val("train");
  cmd->add_option("--group", a->options.group,
                  "prompts per image sharing one prefix (0: plain batches of bench.batch prompts; "
                  "default bench.group)");
  cmd->add_flag("!--no-share", a->options.share,
                "run each group's prompts as full sequences (the baseline for the sharing gain)");
  cmd->add_flag("--with-unshared", a->options.with_unshared,
                "also run each mode without sharing, interleaved (the sharing gain in one run)");
  cmd->add_option("--steps", a->options.steps, "measured steps (default bench.steps)");
  cmd->add_option("--shards", a->options.shards, "take images from these shards through the prefetching reader");
  cmd->add_flag("--profile", a->options.profile, "rank the measured steps' operators by self time");
  cmd->add_flag("--with-reference-kernels", a->options.with_reference_kernels,
                "also run every variant on the plain ATen kernels, interleaved (the fused kernels' gain)");
  cmd->add_option("--without-kernel", a->options.without_kernels,
                  "also run every variant with this one kernel on its plain ATen composition, interleaved "
                  "(its gain alone; repeatable): " + fmt::format("{}", fmt::join(kernel_names(), ", ")));
  cmd->add_flag("--with-batch-invariant", a->options.with_batch_invariant,
                "also run every variant with batch-invariant products, interleaved (what motif serve's exact "
                "batching costs)");
  cmd->add_flag("!--no-bf16-deviation", a->options.bf16_deviation,
                "with train.bf16, skip the fp32 step on the same weights (it needs an fp32 copy of the model)");
  cmd->add_option("--lora-dtype", a->options.lora_dtypes,
                  "the LoRA branch: f32, bf16 (scoring: motif score --lora-dtype bf16; training: train.bf16_lora), or "
                  "f32,bf16: every variant with each, interleaved (default: training as configured, scoring f32)")
      ->delimiter(',');
  cmd->add_option("--set", a->sets, "override a key: --set train.bf16=true (repeatable)");
  return [a] {
    const auto config = bench::load_bench_config(a->config, a->sets);
    // Under motif launch (WORLD_SIZE > 1) training steps average their gradients over the ranks.
    const auto group = distributed::join_world();
    a->options.world = group.get();
    auto result = bench::run_bench(config, a->options);
    for (auto& r : result) r.heap_pages = heap_pages_description();
    if (group == nullptr || group->rank() == 0) {
      std::printf("%s", bench::bench_report(result).c_str());
      std::fflush(stdout);
    }
  };
}

}  // namespace motif::cli
