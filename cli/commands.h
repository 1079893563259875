// Subcommand registry. Each cli/cmd_<name>.cpp defines one `register_<name>(CLI::App&)` that adds
// its subcommand and returns the action to run when it is selected.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace motif::cli {

using Action = std::function<void()>;

void register_all(CLI::App& app);

// --force for commands that replace a folder (common/output_policy.h): replace --out although it
// holds no motif marker of its kind; /, $HOME, the working directory and inputs stay refused.
void add_force_flag(CLI::App* cmd, bool& force);

// --follow-symlinks for commands reading data under a root (data::set_follow_symlinks).
void add_follow_symlinks_flag(CLI::App* cmd);
void run_selected(CLI::App& app);

// One per command file; add new ones to commands.cpp.
Action register_inspect(CLI::App& app);
Action register_train(CLI::App& app);
Action register_eval(CLI::App& app);
Action register_score(CLI::App& app);
Action register_rank(CLI::App& app);
Action register_forward(CLI::App& app);
Action register_convert(CLI::App& app);
Action register_init(CLI::App& app);
Action register_tokenize(CLI::App& app);
Action register_preprocess(CLI::App& app);
Action register_synth(CLI::App& app);
Action register_build_shards(CLI::App& app);
Action register_shards(CLI::App& app);
Action register_render(CLI::App& app);
Action register_merge(CLI::App& app);
Action register_bench(CLI::App& app);
Action register_cache_features(CLI::App& app);
Action register_sweep(CLI::App& app);
Action register_launch(CLI::App& app);
Action register_serve(CLI::App& app);

}  // namespace motif::cli
