#include "common/exit_guard.h"

#include <atomic>

namespace motif {
namespace {
std::atomic<bool> g_fast_exit{false};
}  // namespace

void request_fast_exit() { g_fast_exit = true; }
bool fast_exit_requested() { return g_fast_exit; }

}  // namespace motif
