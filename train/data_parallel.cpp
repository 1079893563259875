#include "train/data_parallel.h"

#include <torch/torch.h>

#include <chrono>
#include <cstring>

#include <fmt/format.h>

#include "common/hashing.h"

namespace motif::train {

std::string tensors_hash(const std::vector<std::pair<std::string, at::Tensor>>& named) {
  uint64_t h = fnv1a64("motif trainable");
  for (const auto& [name, tensor] : named) {
    h = splitmix64(h ^ fnv1a64(name));
    for (const auto d : tensor.sizes()) h = splitmix64(h ^ static_cast<uint64_t>(d));
    const auto t = tensor.detach().contiguous();
    const auto* bytes = static_cast<const unsigned char*>(t.data_ptr());
    const size_t n = static_cast<size_t>(t.numel()) * t.element_size();
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
      uint64_t word;
      std::memcpy(&word, bytes + i, 8);
      h = splitmix64(h ^ word);
    }
    for (; i < n; ++i) h = splitmix64(h ^ bytes[i]);
  }
  return hex64(h);
}

void verify_same_start(distributed::ProcessGroup& group, const StartFingerprint& mine) {
  const std::pair<const char*, const std::string*> fields[] = {{"config", &mine.config},
                                                               {"shards", &mine.data},
                                                               {"resumed step", &mine.resumed},
                                                               {"trainable parameters", &mine.trainable}};
  for (const auto& [what, value] : fields) {
    const auto all = group.all_gather_bytes(std::string("start/") + what, *value);
    for (int r = 1; r < group.size(); ++r) {
      if (all[static_cast<size_t>(r)] == all[0]) continue;
      throw distributed::DistributedError(fmt::format(
          "rank {} started with other {} than rank 0 ({} vs {}): every rank must run the same command on the same "
          "shards and weights",
          r, what, all[static_cast<size_t>(r)], all[0]));
    }
  }
}

GradientAverager::GradientAverager(distributed::ProcessGroup& group,
                                   const std::vector<std::pair<std::string, at::Tensor>>& trainable,
                                   int64_t bucket_bytes)
    : group_(group) {
  for (const auto& [name, t] : trainable) parameters_.push_back(t);
  auto close = [&](size_t first, size_t last, int64_t elements) {
    const bool carries_loss = last == parameters_.size();
    buckets_.push_back({first, last, at::empty({elements + (carries_loss ? 1 : 0)}, at::TensorOptions().dtype(at::kFloat))});
    bytes_ += buckets_.back().flat.numel() * 4;
  };
  size_t first = 0;
  int64_t in_bucket = 0;  // elements
  for (size_t i = 0; i < parameters_.size(); ++i) {
    const int64_t n = parameters_[i].numel();
    if (in_bucket > 0 && (in_bucket + n) * 4 > bucket_bytes) {
      close(first, i, in_bucket);
      first = i;
      in_bucket = 0;
    }
    in_bucket += n;
  }
  close(first, parameters_.size(), in_bucket);  // the last bucket also carries the loss
}

double GradientAverager::average(double loss) {
  const auto t0 = std::chrono::steady_clock::now();
  at::NoGradGuard no_grad;
  const double world = static_cast<double>(group_.size());
  double mean_loss = loss;
  for (auto& [first, last, flat] : buckets_) {
    int64_t offset = 0;
    for (size_t i = first; i < last; ++i) {
      const auto& p = parameters_[i];
      auto slot = flat.narrow(0, offset, p.numel());
      if (p.grad().defined()) {
        slot.copy_(p.grad().reshape({-1}));
      } else {
        slot.zero_();
      }
      offset += p.numel();
    }
    const bool carries_loss = last == parameters_.size();
    if (carries_loss) flat[offset] = static_cast<float>(loss);
    std::vector<at::Tensor> one{flat};
    group_.all_reduce_sum(one);
    flat.div_(world);
    offset = 0;
    for (size_t i = first; i < last; ++i) {
      auto& p = parameters_[i];
      auto slot = flat.narrow(0, offset, p.numel()).view(p.sizes());
      if (p.grad().defined()) {
        p.mutable_grad().copy_(slot);
      } else {
        p.mutable_grad() = slot.to(p.scalar_type()).clone();
      }
      offset += p.numel();
    }
    if (carries_loss) mean_loss = flat[offset].item<double>();
  }
  seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return mean_loss;
}

}  // namespace motif::train
