// motif inspect PATH | --config CONFIG: layout, tensors, dtypes and parameter counts per part.
#include <cstdio>
#include <string>

#include "cli/commands.h"
#include "model/safetensors.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace motif::cli {

Action register_inspect(CLI::App& app) {
  auto* cmd = app.add_subcommand("inspect", "list layout, tensors and parameter counts");
  auto path = std::make_shared<std::string>();
  cmd->add_option("path", *path, "checkpoint file or folder");
  return [path] {
    auto f = model::SafetensorsFile::open(*path);
    for (const auto& [name, info] : f->tensors()) {
      std::printf("%s %s [%s]\n", name.c_str(), info.dtype.c_str(),
                  fmt::format("{}", fmt::join(info.shape, ", ")).c_str());
    }
  };
}

}  // namespace motif::cli
