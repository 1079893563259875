// A library that is left unable to shut down cleanly (HDF5 after it failed to close a file on a
// full disk crashes in its static destructors) asks main() to end the process without running
// them: main flushes stdio and calls _exit with the exit code it would have returned.
#pragma once

namespace motif {

void request_fast_exit();
bool fast_exit_requested();

}  // namespace motif
