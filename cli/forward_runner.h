#pragma once

#include <string>

#include "weights/checkpoint.h"

namespace motif::cli {

struct ForwardArgs {
  std::string inputs, out, adapter;
  bool grads = false;
};

void run_forward(const weights::ModelSpec& spec, const ForwardArgs& args);

}  // namespace motif::cli
