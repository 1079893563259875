#include "weights/vision_hash.h"

#include <fmt/format.h>
#include <torch/torch.h>

#include <algorithm>
#include <cstring>
#include <map>

#include "common/hashing.h"
#include "model/llava.h"
#include "common/mapped_pages.h"

namespace motif::weights {
namespace {

// Word-at-a-time 64-bit hash: each 8-byte little-endian word is xored in and mixed with the
// splitmix64 finaliser (a tail shorter than 8 bytes is zero-padded, its length hashed after).
class Hasher {
 public:
  void word(uint64_t w) {
    h_ ^= w;
    h_ = splitmix64(h_);
  }
  void bytes(const void* data, size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
      uint64_t w;
      std::memcpy(&w, p + i, 8);
      word(w);
    }
    uint64_t tail = 0;
    if (i < n) std::memcpy(&tail, p + i, n - i);
    word(tail);
    word(static_cast<uint64_t>(n));
  }
  void text(const std::string& s) { bytes(s.data(), s.size()); }
  void number(double v) {
    uint64_t w;
    std::memcpy(&w, &v, 8);
    word(w);
  }
  uint64_t value() const { return h_; }

 private:
  uint64_t h_ = 0x6d6f746966766973ULL;  // "motifvis"
};

}  // namespace

uint64_t vision_weights_hash(model::LlavaImpl& model) {
  const auto& c = model.config;
  Hasher h;
  h.text("motif.vision_weights_hash.v1");
  h.word(static_cast<uint64_t>(c.vision_feature_layer));
  h.text(c.vision_feature_select_strategy);
  h.word(static_cast<uint64_t>(c.vision.image_size));
  h.word(static_cast<uint64_t>(c.vision.patch_size));
  h.text(c.vision.hidden_act);
  h.number(c.vision.layer_norm_eps);
  std::map<std::string, at::Tensor> tensors;  // name order: independent of registration order
  for (const auto& item : model.vision_model->named_parameters(/*recurse=*/true)) {
    tensors.emplace("p:" + item.key(), item.value());
  }
  for (const auto& item : model.vision_model->named_buffers(/*recurse=*/true)) {
    tensors.emplace("b:" + item.key(), item.value());
  }
  at::NoGradGuard no_grad;
  for (const auto& [name, tensor] : tensors) {
    h.text(name);
    h.text(c10::toString(tensor.scalar_type()));
    h.word(static_cast<uint64_t>(tensor.dim()));
    for (int64_t d : tensor.sizes()) h.word(static_cast<uint64_t>(d));
    const at::Tensor t = tensor.detach().to(at::kCPU).contiguous();
    h.bytes(t.data_ptr(), t.numel() * t.element_size());
    // Read once: a run on cached features never runs the tower, so its pages need not stay.
    drop_mapped_pages(t.data_ptr(), t.nbytes());
  }
  return h.value();
}

std::string vision_hash_hex(uint64_t hash) { return hex64(hash); }

}  // namespace motif::weights
