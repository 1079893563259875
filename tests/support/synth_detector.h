// What the detector command tests (score, rank, serve) share: demo folders written by `motif
// synth` (8 frames of 64 px each) and the hf-tiny fixture model with its PEFT adapter (B != 0, so
// it changes the logits), as the --model/--adapter flags that load it.
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/support/test_support.h"

namespace motif::test {

struct SynthDetector {
  std::string dir, synth, adapter;
  std::vector<std::string> demos;  // demo folders, sorted

  // `synth_flags`: e.g. "--human 3 --robot 3 --seed 3".
  SynthDetector(const std::string& tag, const std::string& synth_flags)
      : dir(temp_dir(tag)), synth(dir + "/synth"), adapter(dir + "/peft") {
    namespace fs = std::filesystem;
    std::string log;
    if (run_command(fmt::format("{} synth --out {} {} --frames 8 --frame-size 64", motif_binary(), synth, synth_flags),
                    &log) != 0) {
      throw std::runtime_error("motif synth failed:\n" + log);
    }
    for (const auto& e : fs::directory_iterator(synth + "/demos")) demos.push_back(e.path().string());
    std::sort(demos.begin(), demos.end());
    fs::create_directories(adapter);
    fs::copy_file(fixture("hf-tiny/adapter_config.json"), adapter + "/adapter_config.json");
    fs::copy_file(fixture("hf-tiny/lora_adapter.safetensors"), adapter + "/adapter_model.safetensors");
  }

  std::string detector_args() const {
    return fmt::format("--model {} --config {} --adapter {} --tokenizer {}", fixture("hf-tiny/model.safetensors"),
                       fixture("hf-tiny/config.json"), adapter, fixture("hf-tiny/tokenizer/tokenizer.model"));
  }
};

}  // namespace motif::test
