// Activation checkpointing (reentrant, like torch.utils.checkpoint with use_reentrant=True):
// forward runs `fn` without recording a graph; backward recomputes it with grad enabled and
// back-propagates, accumulating parameter gradients (LoRA, projector) as usual. The recompute sees
// the default CPU generator's state as the forward saw it (preserve_rng_state=True), so dropout
// masks — and so the gradients — are the forward's; the generator continues where it was after.
#pragma once

#include <ATen/core/Tensor.h>

#include <functional>

namespace motif::model {

at::Tensor checkpointed(std::function<at::Tensor(const at::Tensor&)> fn, const at::Tensor& x);

}  // namespace motif::model
