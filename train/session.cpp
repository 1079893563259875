#include "train/session.h"

#include <torch/torch.h>

#include "common/error.h"
#include "common/install_paths.h"
#include "common/log.h"
#include "distributed/world.h"
#include "kernels/blas_gemm.h"
#include "kernels/threads.h"
#include "lora/adapter_io.h"
#include "lora/inject.h"
#include "model/linear.h"
#include "model/two_part_decoder.h"
#include "weights/checkpoint.h"
#include "weights/safetensors.h"

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <set>

namespace motif::train {

Session open_session(const TrainConfig& cfg, const std::string& adapter_dir) {
  configure_threads(static_cast<int>(cfg.train.threads), cfg.train.bf16);  // --threads still wins
  Session s;
  s.config = cfg;
  weights::ModelSpec spec;
  spec.weights = cfg.model.weights;
  spec.config = !cfg.model.config.empty() ? cfg.model.config : cfg.model.preset;
  spec.vision = cfg.model.vision;
  spec.dtype = cfg.model.dtype == WeightsDtype::kBF16 ? at::kBFloat16 : at::kFloat;
  if (!spec.weights.empty()) {
    auto loaded = weights::load_model(spec);
    s.model_config = loaded.config;
    s.model = loaded.model;
  } else {
    s.model_config = weights::resolve_config(spec);
    s.model = model::Llava(s.model_config, at::TensorOptions().dtype(spec.dtype));
    weights::init_random_weights(s.model, static_cast<uint64_t>(cfg.model.init_seed));
    log_info("model: {} randomly initialised (seed {}), no pretrained weights", s.model_config.name,
             cfg.model.init_seed);
  }
  if (!adapter_dir.empty()) {
    s.adapter = lora::load_adapter(adapter_dir, s.model);
  } else if (cfg.lora.enabled) {
    lora::LoraConfig lc = cfg.lora;
    if (!lc.target_modules.empty()) lc.target_regex.clear();  // the list form wins
    lc.base_model_name_or_path = cfg.model.weights.empty() ? s.model_config.name : cfg.model.weights;
    lc.validate(cfg.source_file + ": lora");
    s.adapter = lora::inject_lora(s.model, lc, cfg.train.seed);
  }
  if (s.adapter && cfg.train.bf16_lora) s.adapter->set_bf16_products(true);  // in training mode only
  use_run_dtypes(s);
  s.tokenizer = processor::Tokenizer::load(resolve_shipped(cfg.tokenizer));
  s.builder = std::make_unique<BatchBuilder>(
      s.tokenizer, s.model_config,
      PromptSettings{processor::system_prompt(cfg.data.system_prompt), cfg.data.question, cfg.train.loss});
  return s;
}

namespace {

// The base tensors (canonical names) a run with `trainable` trains in full.
bool trains_in_full(const TrainableSection& tr, const std::string& name) {
  return (tr.projector && name.rfind("multi_modal_projector.", 0) == 0) ||
         (tr.vision_tower && name.rfind("vision_tower.", 0) == 0) ||
         (tr.language_model && name.rfind("language_model.", 0) == 0);
}

bool is_adapter_tensor(const std::string& name) {
  return name.find(".lora_A.") != std::string::npos || name.find(".lora_B.") != std::string::npos;
}

}  // namespace

void use_run_dtypes(Session& s) {
  at::NoGradGuard no_grad;
  const auto& tr = s.config.trainable;
  int64_t widened = 0;
  for (auto& item : s.model->named_parameters(/*recurse=*/true)) {
    if (is_adapter_tensor(item.key()) || !trains_in_full(tr, item.key())) continue;
    if (item.value().scalar_type() != at::kFloat) {
      // Stored in bf16 (model.dtype bf16, e.g. the 7B config's projector): an fp32 master that
      // starts from the stored values (the widening is exact).
      item.value().set_data(item.value().to(at::kFloat));
      ++widened;
    }
  }
  if (widened > 0) log_info("trained in full: {} tensors stored in bf16 held as fp32 masters", widened);
  if (!s.config.train.bf16) return;
  // The frozen linears' weights in bf16 (oneDNN's bf16 GEMMs on fp32 activations), and the frozen
  // token table: its rows are gathered, and a bf16 row widened is exactly the fp32 one
  // (LlamaForCausalLM::embed), so fp32 would only hold 4 B instead of 2 per entry (at 7B 525 MB of
  // heap where the bf16 table stays mapped). Every other frozen tensor — norms, the tower's
  // embeddings, biases — in fp32, also when the checkpoint was bf16 (model.dtype bf16), so the
  // activations and the fused kernels stay fp32.
  std::set<const c10::TensorImpl*> bf16_tensors{s.model->language_model->model->embed_tokens_weight.unsafeGetTensorImpl()};
  for (const auto& module : s.model->modules(/*include_self=*/false)) {
    if (auto* linear = module->as<model::LinearImpl>()) bf16_tensors.insert(linear->weight.unsafeGetTensorImpl());
  }
  for (auto& item : s.model->named_parameters(/*recurse=*/true)) {
    auto& p = item.value();
    if (is_adapter_tensor(item.key()) || trains_in_full(tr, item.key()) || !p.is_floating_point()) continue;
    const auto dtype = bf16_tensors.count(p.unsafeGetTensorImpl()) > 0 ? at::kBFloat16 : at::kFloat;
    if (p.scalar_type() != dtype) p.set_data(p.to(dtype));
  }
  static std::once_flag told;  // once per process (a bench opens several sessions)
  if (!native_bf16_gemm()) std::call_once(told, [] {
    log_info("train.bf16: this CPU has no bf16 GEMM in oneDNN (it needs AVX-512); the bf16 weights are widened "
             "to fp32 for each product: half the weight memory, fp32's speed, bf16's numbers");
  });
}

void select_trainable(Session& s) {
  for (auto& p : s.model->parameters()) p.set_requires_grad(false);
  s.trainable.clear();
  if (s.adapter) {
    for (auto& [name, t] : s.adapter->named_parameters()) {
      t.set_requires_grad(true);
      s.trainable.emplace_back(name, t);
    }
  }
  for (auto& item : s.model->named_parameters(/*recurse=*/true)) {
    if (is_adapter_tensor(item.key()) || !trains_in_full(s.config.trainable, item.key())) continue;
    item.value().set_requires_grad(true);
    s.trainable.emplace_back(item.key(), item.value());
  }
}

std::string frozen_weights_to_heap(Session& s) {
  if (const char* v = std::getenv("MOTIF_HEAP_WEIGHTS"); v != nullptr && std::string(v) == "0") {
    return "left as loaded (MOTIF_HEAP_WEIGHTS=0)";
  }
  if (const auto local = distributed::world_from_env().local_world_size; local > 1) {
    return fmt::format("left as loaded ({} ranks on this host share the page cache)", local);
  }
  auto& decoder = *s.model->language_model->model;
  model::pack_two_part_weights(decoder);              // q, k, v and gate, up: copied as packed
  model::copy_mapped_weights_to_heap(*decoder.layers);  // o_proj, down_proj
  return "copied to the heap";
}

void prepare_for_scoring(Session& s) {
  s.model->eval();
  if (!s.adapter) return;
  s.adapter->set_training(false);
  for (const auto& layer : s.adapter->layers()) {
    if (layer.base->weight.scalar_type() != at::kFloat) return;
  }
  s.adapter->merge();
}

void score_with_bf16_lora(Session& s, const std::string& where) {
  if (!s.adapter || s.adapter->layers().empty()) {
    throw ConfigError(fmt::format("{}: this detector has no LoRA adapter", where));
  }
  if (s.adapter->merged()) {
    throw ConfigError(fmt::format("{}: the frozen weights are fp32, so the adapter is merged into them (exact); "
                                  "a bf16 branch is for bf16 weights (a train.bf16 run, or --dtype bf16)", where));
  }
  s.adapter->round_factors_to_bf16();
}

}  // namespace motif::train

namespace motif::train {

Session open_run(const std::string& run_dir, bool best) {
  auto config = load_train_config(run_dir + "/config.yaml");
  const std::string adapter_dir = run_dir + (best ? "/best" : "/adapter");
  const bool has_adapter = std::filesystem::exists(adapter_dir + "/adapter_config.json");
  if (config.lora.enabled && !has_adapter) {
    throw DataError(fmt::format("{}: no adapter (adapter_config.json) — has the run finished?", adapter_dir));
  }
  config.lora.enabled = has_adapter;
  // A run that trained the projector keeps it beside the adapter; without that file the base
  // projector would be used silently.
  if (has_adapter && config.trainable.projector &&
      !std::filesystem::exists(adapter_dir + "/" + lora::kProjectorFile) &&
      !std::filesystem::exists(adapter_dir + "/non_lora_trainables.bin")) {
    throw DataError(fmt::format("{}: no {}, but the run trained the projector "
                                "(trainable.projector in {}/config.yaml): the trained projector is missing",
                                adapter_dir, lora::kProjectorFile, run_dir));
  }
  Session s = open_session(config, has_adapter ? adapter_dir : "");
  // The best step's fully trained base tensors when it saved them (else the final ones).
  const auto best_trained = run_dir + "/best/trainable.safetensors";
  const auto trained = best && std::filesystem::exists(best_trained) ? best_trained : run_dir + "/trainable.safetensors";
  if (std::filesystem::exists(trained)) {
    auto f = weights::SafetensorsFile::open(trained);
    auto params = s.model->named_parameters(/*recurse=*/true);
    at::NoGradGuard no_grad;
    for (const auto& [name, info] : f->tensors()) {
      // LoRA tensors come from the adapter; the rest are base tensors trained in full.
      if (name.rfind("base_model.", 0) == 0 || name == "rng.cpu") continue;
      auto* p = params.find(name);
      MOTIF_CHECK(p != nullptr, "{}: tensor \"{}\" is not a model parameter", trained, name);
      p->copy_(f->tensor(name));
    }
  }
  s.model->eval();
  if (s.adapter) s.adapter->set_training(false);
  return s;
}

}  // namespace motif::train
