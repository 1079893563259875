#include "kernels/batch_invariant.h"

#include <atomic>

namespace motif {
namespace {

std::atomic<bool> g_batch_invariant{false};

}  // namespace

bool batch_invariant_products() { return g_batch_invariant.load(std::memory_order_relaxed); }

void set_batch_invariant_products(bool on) { g_batch_invariant.store(on); }

ScopedBatchInvariantProducts::ScopedBatchInvariantProducts(bool on) : previous_(g_batch_invariant.exchange(on)) {}
ScopedBatchInvariantProducts::~ScopedBatchInvariantProducts() { g_batch_invariant.store(previous_); }

}  // namespace motif
