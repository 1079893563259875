// Which process this is in a data-parallel job, from torchrun's environment variables:
//   RANK (0..WORLD_SIZE-1), WORLD_SIZE, LOCAL_RANK, LOCAL_WORLD_SIZE, MASTER_ADDR, MASTER_PORT
// plus MOTIF_DIST_TIMEOUT (seconds a rank waits for the others to arrive or answer; default 300).
// WORLD_SIZE unset or 1 is one process: nothing distributed happens. `motif launch` sets these for
// its workers; any launcher that sets them (torchrun's convention, Slurm via docs/distributed.md)
// works too.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <string>

namespace motif::distributed {

struct WorldInfo {
  int rank = 0;
  int world_size = 1;
  int local_rank = 0;
  int local_world_size = 1;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  std::chrono::seconds timeout{300};

  bool distributed() const { return world_size > 1; }
};

// From the process environment; a malformed or inconsistent variable is a ConfigError naming it.
WorldInfo world_from_env();

// The same from an explicit map (tests; the launcher's own check).
WorldInfo world_from(const std::map<std::string, std::string>& env);

// Removes torchrun's variables from this process's environment, so that what it runs next (a
// sweep's training runs under `motif launch -- sweep`) runs as one process.
void leave_world_env();

}  // namespace motif::distributed
