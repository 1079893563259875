// The train tests' session on the tiny config and SynthShards: LoRA without dropout and with a
// non-zero B (so every LoRA tensor gets a gradient), the shards' first demos as example groups,
// and the trainable tensors' gradients taken (and cleared) after a backward.
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "data/pair_stream.h"
#include "tests/support/synth_shards.h"
#include "tests/support/test_support.h"
#include "train/batch.h"
#include "train/session.h"
#include "train/train_config.h"

namespace motif::test {

inline train::Session tiny_session(const std::vector<std::string>& extra_overrides = {}) {
  std::vector<std::string> overrides{"tokenizer=" + fixture("hf-tiny/tokenizer/tokenizer.model"),
                                     "data.shards=" + SynthShards::path(), "lora.dropout=0"};
  overrides.insert(overrides.end(), extra_overrides.begin(), extra_overrides.end());
  auto s = train::open_session(train::load_train_config(repo_root() + "/configs/tiny.yaml", overrides));
  train::select_trainable(s);
  at::NoGradGuard no_grad;
  for (auto& [name, t] : s.trainable) {
    if (name.find("lora_B") != std::string::npos) t.normal_(0.0, 0.05);
  }
  return s;
}

// The first n groups (demos) of the train split, as examples.
inline std::vector<std::vector<train::Example>> first_groups(int n) {
  data::PairStreamOptions o;
  o.split = "train";
  o.shuffle = false;
  o.mode = data::StreamMode::kGroups;
  data::PairStream stream(SynthShards::path(), o);
  stream.start_epoch(0);
  std::vector<std::vector<train::Example>> out;
  while (static_cast<int>(out.size()) < n) {
    auto g = stream.next_group();
    if (!g) break;
    auto& members = out.emplace_back();
    for (const auto& p : g->pairs) {
      members.push_back({g->image, p.task, p.motion, p.label, p.category, p.agent, p.split, p.demo_id, {}});
    }
  }
  return out;
}

// The trainable tensors' gradients (undefined where none), cleared for the next backward.
inline std::vector<at::Tensor> take_grads(train::Session& s) {
  std::vector<at::Tensor> out;
  for (auto& [name, t] : s.trainable) {
    out.push_back(t.grad().defined() ? t.grad().clone() : at::Tensor());
    if (t.grad().defined()) t.mutable_grad() = at::Tensor();
  }
  return out;
}

}  // namespace motif::test
