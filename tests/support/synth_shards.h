// Shards for the train tests, built once per test binary on first use by running `motif synth`
// (20 human + 20 robot demos) and `motif build-shards` (traj, 10 negatives, 28 px) into a temp dir.
#pragma once

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tests/support/test_support.h"

namespace motif::test {

struct SynthShards {
  static const std::string& path() {
    static const std::string shards = build();
    return shards;
  }
  static std::string build() {
    const auto dir = temp_dir("trainer_shards");
    const auto synth = dir + "/synth";
    std::string log;
    if (run_command(fmt::format("{} synth --out {} --human 20 --robot 20 --seed 1", motif_binary(), synth), &log) !=
        0) {
      ADD_FAILURE() << "motif synth failed:\n" << log;
      return "";
    }
    if (run_command(fmt::format("{} build-shards --manifest {}/manifest.json --root {} --out {}/shards "
                                "--representation traj --negatives 10 --image-size 28",
                                motif_binary(), synth, synth, dir),
                    &log) != 0) {
      ADD_FAILURE() << "motif build-shards failed:\n" << log;
      return "";
    }
    return dir + "/shards";
  }
};

}  // namespace motif::test
