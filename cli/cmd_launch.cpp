// motif launch [--nnodes K --node-rank R] [--nproc-per-node P] [--master-addr H --master-port N]
//              [--all-ranks] -- COMMAND [ARGS…]
// Runs COMMAND (train, …) as P data-parallel workers of this node with torchrun's environment
// (distributed/launcher.h); the same command on each of K nodes makes a world of K·P ranks.
#include <memory>

#include "cli/commands.h"
#include "distributed/launcher.h"

namespace motif::cli {

Action register_launch(CLI::App& app) {
  auto* cmd = app.add_subcommand("launch", "run a command as data-parallel workers (torchrun's environment)");
  auto o = std::make_shared<distributed::LaunchOptions>();
  auto grace = std::make_shared<int>(static_cast<int>(o->grace.count()));
  cmd->add_option("--nproc-per-node", o->nproc_per_node, "worker processes on this node")->capture_default_str();
  cmd->add_option("--nnodes", o->nnodes, "nodes (hosts) in the job")->capture_default_str();
  cmd->add_option("--node-rank", o->node_rank, "this node's index, 0 … nnodes-1")->capture_default_str();
  cmd->add_option("--master-addr", o->master_addr, "address of node 0 (serves the rendezvous)")->capture_default_str();
  cmd->add_option("--master-port", o->master_port, "its TCP port")->capture_default_str();
  cmd->add_flag("--all-ranks", o->all_ranks, "show every worker's output (default: rank 0's)");
  cmd->add_option("--grace", *grace, "seconds between SIGTERM and SIGKILL when stopping the workers")
      ->capture_default_str();
  cmd->add_option("command", o->command, "the motif command and its arguments, after --")->required();
  cmd->positionals_at_end(true);
  return [o, grace] {
    o->grace = std::chrono::seconds(*grace);
    distributed::launch(*o);
  };
}

}  // namespace motif::cli
