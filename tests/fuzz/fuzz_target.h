// One fuzz target per parser of untrusted files. MOTIF_FUZZ_TARGET(name) { ... } defines the body
// run on each input; it returns 0 and lets motif::Error (the parser's clean refusal) end the input.
// Built two ways:
//   - by scripts/fuzz.sh with clang and -fsanitize=fuzzer,address,undefined (MOTIF_LIBFUZZER
//     defined): the body becomes LLVMFuzzerTestOneInput of its own binary;
//   - in the test suite (FuzzSeeds.*): the bodies register by name and run over tests/fuzz/corpus/,
//     so every seed and every regression input stays a test case.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>

namespace motif::fuzz {

using Target = int (*)(const uint8_t* data, size_t size);
std::map<std::string, Target>& targets();

struct Register {
  Register(const char* name, Target target) { targets()[name] = target; }
};

// The input as a file named `name` (for parsers that read paths; some infer things from the name)
// in a per-process folder, rewritten for each input.
std::string input_file(const uint8_t* data, size_t size, const std::string& name);

}  // namespace motif::fuzz

#ifdef MOTIF_LIBFUZZER
#define MOTIF_FUZZ_TARGET(name)                                                                     \
  static int fuzz_##name(const uint8_t* data, size_t size);                                        \
  extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) { return fuzz_##name(data, size); } \
  static int fuzz_##name(const uint8_t* data, size_t size)
#else
#define MOTIF_FUZZ_TARGET(name)                                                                     \
  static int fuzz_##name(const uint8_t* data, size_t size);                                        \
  static const ::motif::fuzz::Register register_##name(#name, fuzz_##name);                        \
  static int fuzz_##name(const uint8_t* data, size_t size)
#endif
