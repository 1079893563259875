#include "cli/commands.h"

#include <map>
#include <string>

#include "data/manifest.h"

namespace motif::cli {
namespace {
std::map<CLI::App*, Action>& actions() {
  static std::map<CLI::App*, Action> a;
  return a;
}
void add(CLI::App& app, Action (*reg)(CLI::App&)) {
  const size_t before = app.get_subcommands({}).size();
  Action action = reg(app);
  auto subs = app.get_subcommands({});
  if (subs.size() > before) actions()[subs.back()] = std::move(action);
}
}  // namespace

void register_all(CLI::App& app) {
  add(app, register_inspect);
  add(app, register_train);
  add(app, register_eval);
  add(app, register_score);
  add(app, register_rank);
  add(app, register_forward);
  add(app, register_convert);
  add(app, register_init);
  add(app, register_tokenize);
  add(app, register_preprocess);
  add(app, register_synth);
  add(app, register_build_shards);
  add(app, register_shards);
  add(app, register_render);
  add(app, register_merge);
  add(app, register_bench);
  add(app, register_cache_features);
  add(app, register_sweep);
  add(app, register_launch);
  add(app, register_serve);
}

void add_force_flag(CLI::App* cmd, bool& force) {
  cmd->add_flag("--force", force,
                "replace --out even when it is not a folder this command wrote (never /, $HOME, the working "
                "directory, an input or a folder holding one)");
}

void add_follow_symlinks_flag(CLI::App* cmd) {
  cmd->add_flag_function(
      "--follow-symlinks", [](int64_t) { data::set_follow_symlinks(true); },
      "let data paths lead outside their root (--root, --image-folder) through symbolic links");
}

void run_selected(CLI::App& app) {
  for (auto* sub : app.get_subcommands()) {
    auto it = actions().find(sub);
    if (it != actions().end()) it->second();
  }
}

}  // namespace motif::cli
