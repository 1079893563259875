// The optimizer of a MotIF run, shared by `motif train` and `motif bench`: AdamW (betas, eps,
// weight decay from the optim section) in LLaVA's two parameter groups — everything that trains at
// optim.lr, the projector (`multi_modal_projector.*`) at optim.projector_lr — both scaled by the
// schedule's multiplier; gradients clipped to optim.max_grad_norm before each step.
#pragma once

#include <torch/optim/adamw.h>

#include <memory>
#include <string>
#include <vector>

#include "train/session.h"

namespace motif::train {

class TrainingOptimizer {
 public:
  // The session's trainable tensors (select_trainable first); throws when nothing trains.
  TrainingOptimizer(const Session& session, const OptimSection& optim);

  // Every group's learning rate = its base rate · multiplier.
  void set_lr_multiplier(double multiplier);
  double lr() const { return current_lr_; }  // the first group's, as logged

  // Clips (max_grad_norm > 0), steps and drops the gradients (undefined until the next
  // backward); the gradient norm before clipping (0 without clipping).
  double step();

  void save(const std::string& path);
  void load(const std::string& path);

 private:
  OptimSection optim_;
  std::vector<at::Tensor> tensors_;  // every trainable tensor, for clipping
  std::vector<double> base_lrs_;
  double current_lr_ = 0.0;
  std::unique_ptr<torch::optim::AdamW> adamw_;
};

}  // namespace motif::train
