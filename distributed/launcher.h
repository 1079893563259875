// `motif launch`: torchrun's local launcher for motif's own commands. Starts nproc_per_node
// workers of this binary with torchrun's environment (RANK = node_rank · nproc_per_node +
// LOCAL_RANK, WORLD_SIZE = nnodes · nproc_per_node, LOCAL_RANK, LOCAL_WORLD_SIZE, GROUP_RANK,
// MASTER_ADDR, MASTER_PORT; MOTIF_THREADS and OMP_NUM_THREADS = cores / nproc_per_node unless
// set), shows their output line by line prefixed "[rank R] " (rank 0 only, unless all_ranks; a
// failed rank's last lines are shown either way), forwards SIGINT/SIGTERM to them, and when a
// worker fails stops the others (SIGTERM, SIGKILL after the grace period) and reports which rank
// failed and how. Workers die with the launcher (PR_SET_PDEATHSIG).
#pragma once

#include <chrono>
#include <string>
#include <vector>

namespace motif::distributed {

struct LaunchOptions {
  int nnodes = 1;
  int node_rank = 0;
  int nproc_per_node = 1;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  bool all_ranks = false;
  std::chrono::seconds grace{10};      // from SIGTERM to SIGKILL when stopping the others
  std::vector<std::string> command;    // the motif command and its arguments, e.g. {"train", "--config", …}
  std::string program;                 // the executable ("" = this one, /proc/self/exe)
};

// Runs the workers to the end. Returns normally when every worker exited 0; otherwise throws an
// Error naming the first rank that failed and its exit status or signal.
void launch(const LaunchOptions& options);

}  // namespace motif::distributed
