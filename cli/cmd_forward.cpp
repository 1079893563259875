// motif forward --model PATH [--config CONFIG] --inputs IN.safetensors --out OUT.safetensors
// IN: input_ids, attention_mask, pixel_values [, labels] as in the fixture's inputs.safetensors.
// OUT: logits [B,T,V] F32, image_features, vision_selected_features [, loss].
// --adapter DIR applies a PEFT LoRA adapter (lora/adapter_io.h). --grads (needs --adapter and
// labels) backpropagates the loss with only LoRA + projector trainable and adds grad.<name>
// (adapter keys for LoRA, multi_modal_projector.* for the projector, as golden_lora names them).
#include "cli/commands.h"
#include "common/output_policy.h"
#include "cli/forward_runner.h"
#include "cli/model_options.h"

namespace motif::cli {

Action register_forward(CLI::App& app) {
  auto* cmd = app.add_subcommand("forward", "run LLaVA-1.5 on inputs and write logits");
  auto model = add_model_options(cmd);
  auto args = std::make_shared<ForwardArgs>();
  cmd->add_option("--inputs", args->inputs, "input_ids, attention_mask, pixel_values[, labels]")
      ->required();
  cmd->add_option("--out", args->out, "output .safetensors")->required();
  cmd->add_option("--adapter", args->adapter, "PEFT LoRA adapter folder to apply");
  cmd->add_flag("--grads", args->grads, "also write grad.<name> for every trainable tensor");
  return [model, args] {
    check_output_file(args->out, {args->inputs, model->weights, model->config, model->vision, args->adapter});
    run_forward(model->spec(), *args);
  };
}

}  // namespace motif::cli
