// Shared by the LoRA tests: the tiny fixture model, its inputs, and the PEFT adapter folder.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include <torch/torch.h>

#include "lora/adapter.h"
#include "model/config.h"
#include "model/llava.h"
#include "tests/support/test_support.h"
#include "weights/safetensors.h"
#include "weights/tensor_source.h"
#include "weights/weight_loader.h"

namespace motif::lora::test_util {

inline model::Llava load_tiny(c10::ScalarType dtype = at::kFloat) {
  auto config = model::load_hf_config(test::fixture("hf-tiny/config.json"));
  model::Llava m(config, at::TensorOptions().dtype(dtype));
  weights::load_weights(*m,
                      config,
                      *weights::open_tensor_source(test::fixture("hf-tiny/model.safetensors")),
                      {dtype, {}});
  m->eval();
  return m;
}

inline std::shared_ptr<weights::SafetensorsFile> open_fixture(const std::string& rel) {
  return weights::SafetensorsFile::open(test::fixture(rel));
}

inline model::LlavaInputs tiny_inputs() {
  auto f = open_fixture("hf-tiny/inputs.safetensors");
  return {f->tensor("input_ids"),
          f->tensor("attention_mask"),
          f->tensor("labels"),
          f->tensor("pixel_values"),
          {}};
}

// A PEFT folder built from the fixture: adapter_config.json + adapter_model.safetensors (the
// fixture's lora_adapter.safetensors, as PeftModel.save_pretrained wrote it).
inline std::string peft_fixture_folder(const std::string& tag) {
  namespace fs = std::filesystem;
  const auto dir = test::temp_dir(tag) + "/peft";
  fs::create_directories(dir);
  fs::copy_file(test::fixture("hf-tiny/adapter_config.json"), dir + "/adapter_config.json");
  fs::copy_file(test::fixture("hf-tiny/lora_adapter.safetensors"),
                dir + "/adapter_model.safetensors");
  return dir;
}

// Rows of a [B, T, ...] tensor where the merged mask is 1.
inline at::Tensor real_rows(const at::Tensor& t, const at::Tensor& mask) {
  return t.index({mask.to(at::kBool)});
}

}  // namespace motif::lora::test_util
