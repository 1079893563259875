// PEFT's adapter_config.json (every PEFT version's keys, released MotIF checkpoints).
#include "common/error.h"
#include "lora/lora_config.h"
#include "tests/fuzz/fuzz_target.h"

MOTIF_FUZZ_TARGET(adapter_config) {
  const auto path = motif::fuzz::input_file(data, size, "adapter_config.json");
  try {
    const auto config = motif::lora::read_adapter_config(path);
    (void)motif::lora::adapter_config_json(config);
  } catch (const motif::Error&) {
  }
  return 0;
}
