// The --model / --config / --vision / --dtype options shared by every command that loads a model.
#pragma once

#include <CLI/CLI.hpp>

#include <memory>
#include <string>

#include "weights/checkpoint.h"

namespace motif::cli {

struct ModelOptions {
  std::string weights, config, vision, dtype = "f32";
  weights::ModelSpec spec() const;
};

std::shared_ptr<ModelOptions> add_model_options(CLI::App* cmd, bool required = true);

c10::ScalarType parse_dtype(const std::string& name);

}  // namespace motif::cli
