// The safetensors header: length prefix, JSON, dtypes, shapes (64-bit overflow), offsets tiling.
#include "common/error.h"
#include "tests/fuzz/fuzz_target.h"
#include "weights/safetensors_header.h"

MOTIF_FUZZ_TARGET(safetensors_header) {
  try {
    const auto header = motif::weights::parse_safetensors_header(data, size, "input");
    for (const auto& [name, info] : header.tensors) {
      if (info.end < info.begin || header.data_start + info.end > size) __builtin_trap();  // accepted a lie
    }
  } catch (const motif::Error&) {
  }
  return 0;
}
