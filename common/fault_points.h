// Crash points for the crash-consistency tests (tests/cli/crash_consistency_test.cpp). Writing code
// calls fault_point("what") at the instants a kill could land between two steps of a write (after a
// temporary file is complete, between the renames of a swap, between shards, after a training
// step). With MOTIF_KILL_AT=N in the environment the N-th point reached (from 1) sends SIGKILL to
// the process (with MOTIF_KILL_RANK=R as well, only the data-parallel worker of RANK R); with MOTIF_FAULT_TRACE=1 each point prints "fault point N: what" to stderr. Without
// either variable a point costs one load and a branch.
#pragma once

namespace motif {

void fault_point(const char* what);

}  // namespace motif
