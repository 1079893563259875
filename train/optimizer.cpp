#include "train/optimizer.h"

#include <torch/torch.h>

#include "common/allocator.h"
#include "common/error.h"
#include "common/strings.h"

namespace motif::train {

TrainingOptimizer::TrainingOptimizer(const Session& session, const OptimSection& optim) : optim_(optim) {
  std::vector<at::Tensor> main, projector;
  for (const auto& [name, t] : session.trainable) {
    (name.rfind("multi_modal_projector.", 0) == 0 ? projector : main).push_back(t);
    tensors_.push_back(t);
  }
  auto options = [&](double lr) {
    auto o = std::make_unique<torch::optim::AdamWOptions>(lr);
    o->betas({optim.beta1, optim.beta2}).eps(optim.eps).weight_decay(optim.weight_decay);
    return o;
  };
  std::vector<torch::optim::OptimizerParamGroup> groups;
  if (!main.empty()) {
    groups.emplace_back(main, options(optim.lr));
    base_lrs_.push_back(optim.lr);
  }
  if (!projector.empty()) {
    groups.emplace_back(projector, options(optim.projector_lr));
    base_lrs_.push_back(optim.projector_lr);
  }
  MOTIF_CHECK(!groups.empty(), "nothing to train: check lora.enabled and trainable.*");
  current_lr_ = base_lrs_[0];
  adamw_ = std::make_unique<torch::optim::AdamW>(std::move(groups), torch::optim::AdamWOptions(optim.lr));
}

void TrainingOptimizer::set_lr_multiplier(double multiplier) {
  auto& groups = adamw_->param_groups();
  for (size_t i = 0; i < groups.size(); ++i) {
    static_cast<torch::optim::AdamWOptions&>(groups[i].options()).lr(base_lrs_[i] * multiplier);
  }
  current_lr_ = base_lrs_[0] * multiplier;
}

double TrainingOptimizer::step() {
  const double norm =
      optim_.max_grad_norm > 0 ? torch::nn::utils::clip_grad_norm_(tensors_, optim_.max_grad_norm) : 0.0;
  adamw_->step();
  // Gradients are dropped, not zeroed (PyTorch's zero_grad(set_to_none=True)): the next backward
  // allocates them while it frees activations, so the forward pass never holds both (at 7B: 1.3 GB
  // of fp32 gradients). A free pool of 1 GiB or more goes back to the system (common/allocator.h):
  // a 7B step frees ~3 GiB; a small model's step keeps its pages and its speed.
  for (auto& t : tensors_) t.mutable_grad().reset();
  release_free_memory(size_t{1} << 30);
  return norm;
}

void TrainingOptimizer::save(const std::string& path) {
  try {
    torch::serialize::OutputArchive archive;
    adamw_->save(archive);
    archive.save_to(path);
  } catch (const c10::Error& e) {
    throw Error(fmt::format("{}: cannot write the optimizer state (disk full?): {}", path, e.what_without_backtrace()));
  }
}

void TrainingOptimizer::load(const std::string& path) {
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path);
    adamw_->load(archive);
  } catch (const c10::Error& e) {
    throw WeightError(fmt::format("{}: not an optimizer state this run wrote (truncated or corrupt?): {}", path,
                                  first_line(e.what_without_backtrace())));
  }
}

}  // namespace motif::train
