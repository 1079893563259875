// motif shards inspect DIR [--json]: counts per split, category, agent and label, schema version.
#include <cstdio>
#include <memory>

#include "cli/commands.h"
#include "data/shard_inspect.h"

namespace motif::cli {

Action register_shards(CLI::App& app) {
  auto* cmd = app.add_subcommand("shards", "work with HDF5 shard folders");
  cmd->require_subcommand(1);
  auto* inspect = cmd->add_subcommand("inspect", "counts per split, category, agent and label");
  auto dir = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  inspect->add_option("dir", *dir, "shard folder")->required();
  inspect->add_flag("--json", *json, "machine-readable output");
  return [dir, json] {
    const auto s = data::inspect_shards(*dir);
    const std::string text = *json ? data::stats_to_json(s) : data::stats_to_text(s);
    std::fwrite(text.data(), 1, text.size(), stdout);
  };
}

}  // namespace motif::cli
