#include "cli/detector_options.h"

#include <filesystem>

#include "common/error.h"
#include "common/memory_usage.h"
#include "kernels/batch_invariant.h"

namespace motif::cli {

std::shared_ptr<DetectorOptions> add_detector_options(CLI::App* cmd) {
  auto o = std::make_shared<DetectorOptions>();
  cmd->add_option("--run", o->run, "a run folder written by motif train");
  cmd->add_flag("--best", o->best, "with --run: use the best eval checkpoint (RUN/best)");
  cmd->add_option("--model", o->model, "base weights (file or checkpoint folder)");
  cmd->add_option("--adapter", o->adapter, "PEFT LoRA adapter folder");
  cmd->add_option("--config", o->config, "model config (default: beside --model)");
  cmd->add_option("--tokenizer", o->tokenizer, "SentencePiece tokenizer.model (with --model)");
  cmd->add_option("--system-prompt", o->system_prompt, "curious_user (MotIF) or curious_human");
  cmd->add_option("--question", o->question, "question template: motif or fixture");
  cmd->add_option("--dtype", o->dtype,
                  "with --model: frozen weights in memory, f32 (default) or bf16 (as a train.bf16 run scores; "
                  "what a 7B model needs on 24 GB)");
  cmd->add_option("--lora-dtype", o->lora_dtype,
                  "f32 (default: the numbers training computed) or bf16: on bf16 frozen weights, the LoRA branch's "
                  "products on the bf16 GEMM too (A, B rounded once); faster, scores move by bf16 rounding "
                  "(docs/evaluation.md#bf16-lora-branch)")
      ->check(CLI::IsMember({"f32", "bf16"}));
  cmd->add_flag("--batch-invariant", o->batch_invariant,
                "every product in fixed tiles of rows, on one thread each: a prompt gets the same bits beside any "
                "other prompts of its shape, so motif serve --batch-rows answers as motif score --batch-invariant "
                "bit for bit; 0.65-0.88x the speed (docs/serve.md#exactness-and-batching)");
  return o;
}

namespace {

void prepare(train::Session& s, const DetectorOptions& o) {
  train::prepare_for_scoring(s);
  if (o.lora_dtype == "bf16") train::score_with_bf16_lora(s, "--lora-dtype bf16");
  trace_memory("loading the detector");
}

}  // namespace

train::Session open_detector(const DetectorOptions& o) {
  set_batch_invariant_products(o.batch_invariant);
  if (!o.run.empty()) {
    auto s = train::open_run(o.run, o.best);
    prepare(s, o);
    return s;
  }
  if (o.model.empty()) throw ConfigError("give --run RUN, or --model M with --adapter A");
  train::TrainConfig c;
  c.source_file = "<command line>";
  c.model.weights = o.model;
  c.model.config = o.config;
  c.tokenizer = o.tokenizer;
  c.data.shards = "-";
  c.data.system_prompt = parse_enum(o.system_prompt, processor::kSystemPrompts, "--system-prompt");
  c.data.question = parse_enum(o.question, processor::kQuestionTemplates, "--question");
  c.model.dtype = parse_enum(o.dtype, train::kWeightsDtypes, "--dtype");
  c.train.bf16 = c.model.dtype == train::WeightsDtype::kBF16;  // bf16 weights compute as a bf16 run does
  c.lora.enabled = false;
  c.validate();
  auto s = train::open_session(c, o.adapter);
  prepare(s, o);
  return s;
}

std::string detector_name(const DetectorOptions& o) {
  namespace fs = std::filesystem;
  auto leaf = [](const std::string& p) {
    const auto path = fs::path(p).lexically_normal();
    const auto name = (path.has_filename() ? path : path.parent_path()).filename().string();
    return name.empty() ? p : name;
  };
  if (!o.run.empty()) return leaf(o.run) + (o.best ? "/best" : "");
  if (!o.adapter.empty()) return leaf(o.adapter);
  return leaf(o.model);
}

}  // namespace motif::cli
