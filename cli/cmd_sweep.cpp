// motif sweep --config configs/ablations/cotrain.yaml [--out DIR] [--dry-run] [--set k=v ...]
#include <fmt/format.h>

#include <cstdio>

#include "cli/commands.h"
#include "common/atomic_file.h"
#include "common/log.h"
#include "distributed/world.h"
#include "sweep/sweep.h"

namespace motif::cli {

Action register_sweep(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "sweep", "ablations: the co-training and motion-representation studies (resumable, one run per cell/seed)");
  struct Args {
    std::string config, out;
    bool dry_run = false;
    std::vector<std::string> sets;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--config", a->config, "sweep YAML (configs/ablations/*.yaml)")->required();
  cmd->add_option("--out", a->out, "sweep folder (default: out of the sweep YAML)");
  cmd->add_flag("--dry-run", a->dry_run, "print the cells, demo counts, folders and what is done; run nothing");
  cmd->add_option("--set", a->sets,
                  "override a sweep key: --set seeds=[0,1,2] --set run.overrides.train.max_steps=20 (repeatable)");
  return [a] {
    auto overrides = a->sets;
    if (!a->out.empty()) overrides.push_back("out=" + a->out);
    const auto config = sweep::load_sweep_config(a->config, overrides);
    // Under motif launch every worker takes runs of its own (through SWEEP/locks) and trains each
    // as one process: the launcher's world is not a training world here.
    const auto world = distributed::world_from_env();
    if (world.distributed()) {
      log_info("sweep: worker {} of {} (motif launch): runs are shared through the sweep folder's locks", world.rank,
               world.world_size);
      distributed::leave_world_env();
    }
    sweep::SweepOptions options;
    options.dry_run = a->dry_run;
    const auto outcome = sweep::run_sweep(config, options);
    if (a->dry_run) {
      std::printf("%s", outcome.plan.c_str());
      return;
    }
    for (const auto& r : outcome.runs) {
      std::printf("run: %s seed %llu: %s\n", r.cell.c_str(), static_cast<unsigned long long>(r.seed),
                  sweep::to_string(r.status));
    }
    if (!outcome.reports.empty()) std::printf("\n%s\n", read_text_file(outcome.reports.front()).c_str());
    for (const auto& p : outcome.reports) std::printf("report: %s\n", p.c_str());
  };
}

}  // namespace motif::cli
