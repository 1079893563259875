// `motif bench` end to end through the binary on the medium bench shapes: several variants in one
// run (interleaved steps), the ratio table, the scripted last line, and a clear error for a bad mode.
#include <gmock/gmock.h>
#include <fmt/format.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "tests/support/test_support.h"

namespace motif {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

std::string medium_config() { return test::repo_root() + "/configs/bench/medium.yaml"; }

struct Result {
  int code = 0;
  std::string out, err;
};

// ENV: assignments before the binary ("MOTIF_HUGE_PAGES=0").
Result bench(const std::string& args, const std::string& env = "") {
  const auto dir = test::temp_dir("bench_cli");
  const auto out = dir + "/stdout.txt", err = dir + "/stderr.txt";
  Result r;
  // From the repository root: the bench configs name the fixture tokenizer relative to it.
  r.code = test::run_command(fmt::format("{{ cd {} && {} {} --threads 1 bench --config {} --set bench.peak_seconds=0.05 {} > {} 2> {}; }}",
                                         test::repo_root(), env, test::motif_binary(), medium_config(), args, out, err));
  r.out = test::read_file(out);
  r.err = test::read_file(err);
  return r;
}

TEST(BenchCli, TrainAndScoreWithUnsharedBaselinesInOneRun) {
  const auto r = bench("--mode train,score --with-unshared --steps 1 --set bench.warmup=0");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("GEMM peak (measured in this run): fp32"));
  EXPECT_THAT(r.out, HasSubstr("Ratios (samples/s over train shared-prefix"));
  for (const char* variant : {"| train shared-prefix | ", "| train unshared groups | ", "| score shared-prefix | ",
                              "| score unshared groups | "}) {
    EXPECT_THAT(r.out, HasSubstr(variant)) << variant;
  }
  // Scoring has no backward FLOPs; training has.
  std::smatch m;
  const std::regex flops(R"(\| GFLOP per step \(vision / forward / backward\) \| [0-9.]+ / [0-9.]+ / ([0-9.]+) \|)");
  std::vector<double> backward;
  for (auto it = std::sregex_iterator(r.out.begin(), r.out.end(), flops); it != std::sregex_iterator(); ++it) {
    backward.push_back(std::stod((*it)[1]));
  }
  ASSERT_EQ(backward.size(), 4u);
  EXPECT_GT(backward[0], 0.0);
  EXPECT_EQ(backward[2], 0.0);
  // Each ratio row splits into FLOPs and efficiency: ratio = FLOP ratio × (% of peak / the
  // first's), and the ceiling at 100% of the peak is FLOP ratio / the first's share.
  const std::regex row(R"(\| (\w+ [\w -]+) \| ([0-9.]+) \| ([0-9.]+)x \| ([0-9.]+)% \| ([0-9.]+) \| ([0-9.]+)x \| ([0-9.]+)x \|)");
  std::map<std::string, std::array<double, 6>> rows;
  for (auto it = std::sregex_iterator(r.out.begin(), r.out.end(), row); it != std::sregex_iterator(); ++it) {
    rows[(*it)[1]] = {std::stod((*it)[2]), std::stod((*it)[3]), std::stod((*it)[4]),
                      std::stod((*it)[5]), std::stod((*it)[6]), std::stod((*it)[7])};
  }
  ASSERT_EQ(rows.size(), 4u) << r.out;
  const auto& train = rows.at("train shared-prefix");
  const auto& score = rows.at("score shared-prefix");
  EXPECT_DOUBLE_EQ(train[4], 1.0);
  EXPECT_GT(score[4], 1.5) << "scoring skips the backward: fewer FLOPs per sample";
  EXPECT_LT(score[3], train[3]);
  // Within the printed rounding (2 decimals for ratios, 1 for percentages).
  const double rounding = 0.005 / score[1] + 0.005 / score[4] + 0.05 / score[2] + 0.05 / train[2];
  EXPECT_NEAR(score[1], score[4] * score[2] / train[2], rounding * score[1]);
  EXPECT_NEAR(score[5], score[4] / (train[2] / 100), (rounding + 0.005 / score[5]) * score[5]);
  // The last line is the first variant's samples/s, for scripts.
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex(R"(samples_per_s: ([0-9.]+)\n$)"))) << r.out;
  EXPECT_GT(std::stod(m[1]), 0.0);
}

// --profile: ATen's operators and the raw GEMMs by shape, over the first variant's measured steps
// only (not the other variant's steps nor the GEMM peak measured between rounds, 1024² and 2048²).
TEST(BenchCli, ProfileRanksOperatorsAndRawGemmsOfTheFirstVariantOnly) {
  const auto r = bench("--mode train,score --steps 2 --set bench.warmup=0 --profile");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("Operators by self time"));
  EXPECT_THAT(r.out, HasSubstr("Raw GEMMs (gemm_rows"));
  // The medium model's q/k/v/o projections: [rows, 512]·[512, 512]ᵀ, forward.
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(\| \[[0-9]+, 512\]·\[512, 512\]ᵀ \| )"))) << r.out;
  EXPECT_THAT(r.out, Not(HasSubstr("[2048,2048]")));
  EXPECT_THAT(r.out, Not(HasSubstr("[1024,1024]")));
}

// Shards with the bench model's cached tower features: the steps skip the tower (vision time and
// FLOPs 0); without the cache the same shards feed pixels through the tower.
// The fused kernels against the plain ATen ones in one run: both variants step and are compared,
// with the same FLOPs per step (the kernels change how, not what, is computed).
TEST(BenchCli, ReferenceKernelsRunBesideTheFusedOnes) {
  const auto r = bench("--mode train --with-reference-kernels --steps 1 --set bench.warmup=0");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("| train shared-prefix | "));
  EXPECT_THAT(r.out, HasSubstr("| train shared-prefix (reference kernels) | "));
  EXPECT_THAT(r.out, HasSubstr("| fp32 | reference kernels | "));
  std::smatch m;
  const std::regex flops(R"(\| GFLOP per step \(vision / forward / backward\) \| ([0-9.]+ / [0-9.]+ / [0-9.]+) \|)");
  std::vector<std::string> counts;
  for (auto it = std::sregex_iterator(r.out.begin(), r.out.end(), flops); it != std::sregex_iterator(); ++it) {
    counts.push_back((*it)[1]);
  }
  ASSERT_EQ(counts.size(), 2u);
  EXPECT_EQ(counts[0], counts[1]);
}

// Scoring with batch-invariant products beside the tuned products: same FLOPs, its own row.
TEST(BenchCli, BatchInvariantProductsRunBesideTheTunedOnes) {
  const auto r = bench("--mode score --with-batch-invariant --steps 1 --set bench.warmup=0");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("| score shared-prefix | "));
  EXPECT_THAT(r.out, HasSubstr("| score shared-prefix (batch-invariant products) | "));
  EXPECT_THAT(r.out, HasSubstr("| fp32 | batch-invariant products | "));
}

// The kernel's transparent-huge-page setting: the bracketed word of "always [madvise] never".
std::string kernel_thp_mode() {
  const auto line = test::read_file("/sys/kernel/mm/transparent_hugepage/enabled");
  const auto open = line.find('['), close = line.find(']');
  return open != std::string::npos && close > open ? line.substr(open + 1, close - open - 1) : "";
}

// The heap on transparent huge pages (cli/huge_page_heap.h): the report says what the heap ran on
// and how much of it was on huge pages after the steps; MOTIF_HUGE_PAGES=0 keeps tcmalloc's ranges
// on 4 KiB pages.
TEST(BenchCli, HeapRunsOnTransparentHugePagesUnlessTurnedOff) {
  const auto mode = kernel_thp_mode();
  if (mode.empty() || mode == "never") GTEST_SKIP() << "this kernel's transparent huge pages are off";
  const std::regex heap(R"(\| heap \| (.+), ([0-9]+) MB on huge pages after the steps \|)");
  std::smatch m;

  const auto on = bench("--mode train --steps 1 --set bench.warmup=0");
  ASSERT_EQ(on.code, 0) << on.err;
  ASSERT_TRUE(std::regex_search(on.out, m, heap)) << on.out;
  if (m[1].str() == "the build's allocator (no tcmalloc)") GTEST_SKIP() << "a sanitizer build keeps its own allocator";
  EXPECT_EQ(m[1].str(), "transparent huge pages (kernel: " + mode + ")");
  EXPECT_GT(std::stoll(m[2].str()), 0);

  const auto off = bench("--mode train --steps 1 --set bench.warmup=0", "MOTIF_HUGE_PAGES=0");
  ASSERT_EQ(off.code, 0) << off.err;
  ASSERT_TRUE(std::regex_search(off.out, m, heap)) << off.out;
  EXPECT_EQ(m[1].str(), "4 KiB pages (MOTIF_HUGE_PAGES=0)");
  // Under `always` memory the program does not take through tcmalloc (thread stacks) may still be
  // huge; under `madvise` nothing is.
  if (mode == "madvise") {
    EXPECT_EQ(std::stoll(m[2].str()), 0);
  }
}

// The report says where the frozen decoder weights were multiplied from: heap copies (as motif
// train, eval and serve make them), or as loaded under MOTIF_HEAP_WEIGHTS=0 (for comparisons).
TEST(BenchCli, ReportsWhereTheFrozenWeightsAre) {
  const auto copied = bench("--mode train,score --steps 1 --set bench.warmup=0");
  ASSERT_EQ(copied.code, 0) << copied.err;
  EXPECT_THAT(copied.out, HasSubstr("| frozen decoder weights | copied to the heap |"));
  const auto loaded = bench("--mode train --steps 1 --set bench.warmup=0", "MOTIF_HEAP_WEIGHTS=0");
  ASSERT_EQ(loaded.code, 0) << loaded.err;
  EXPECT_THAT(loaded.out, HasSubstr("| frozen decoder weights | left as loaded (MOTIF_HEAP_WEIGHTS=0) |"));
}

// One kernel on its reference beside the fused set; the causal blocks also change the FLOP count
// (a 264-token prefix runs in 2 row blocks: fewer scores than the full causal matrix).
TEST(BenchCli, WithoutKernelRunsThatKernelOnItsReference) {
  const auto r = bench("--mode train --without-kernel causal_blocks --steps 1 --set bench.warmup=0 "
                       "--set bench.prefix_tokens=200");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("| train shared-prefix (without causal_blocks) | "));
  EXPECT_THAT(r.out, HasSubstr("| fp32 | without causal_blocks | "));
  const std::regex flops(R"(\| GFLOP per step \(vision / forward / backward\) \| [0-9.]+ / ([0-9.]+) / ([0-9.]+) \|)");
  std::vector<std::pair<double, double>> counts;  // (forward, backward)
  for (auto it = std::sregex_iterator(r.out.begin(), r.out.end(), flops); it != std::sregex_iterator(); ++it) {
    counts.emplace_back(std::stod((*it)[1]), std::stod((*it)[2]));
  }
  ASSERT_EQ(counts.size(), 2u);
  EXPECT_LT(counts[0].first, counts[1].first);
  EXPECT_LT(counts[0].second, counts[1].second);

  const auto bad = bench("--without-kernel fused_everything --steps 1");
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("unknown kernel 'fused_everything' (known: rms_norm, rope, lora_add"));
}

// Shards of 4 synthetic demos at the medium bench's 112 px, in DIR/shards.
std::string medium_shards(const std::string& dir) {
  const auto m = test::motif_binary();
  EXPECT_EQ(test::run_command(fmt::format("{} synth --out {}/data --human 2 --robot 2 --seed 4 --frames 8 --frame-size 64 "
                                          "> /dev/null 2>&1", m, dir)), 0);
  EXPECT_EQ(test::run_command(fmt::format("{} build-shards --manifest {}/data/manifest.json --root {}/data --out "
                                          "{}/shards --representation traj --negatives 3 --image-size 112 > /dev/null 2>&1",
                                          m, dir, dir, dir)), 0);
  return dir + "/shards";
}

int cache_features(const std::string& shards, const std::string& extra = "") {
  return test::run_command(fmt::format("cd {} && {} cache-features --shards {} --config {} {} > /dev/null 2>&1",
                                       test::repo_root(), test::motif_binary(), shards, medium_config(), extra));
}

TEST(BenchCli, CachedFeaturesSkipTheTower) {
  const auto shards = medium_shards(test::temp_dir("bench_cli_cache"));
  const auto pixels = bench(fmt::format("--mode score --steps 1 --set bench.warmup=0 --shards {}", shards));
  ASSERT_EQ(pixels.code, 0) << pixels.err;
  EXPECT_THAT(pixels.out, HasSubstr("vision: tower on pixels"));
  ASSERT_EQ(cache_features(shards), 0);
  const auto cached = bench(fmt::format("--mode score --steps 1 --set bench.warmup=0 --shards {}", shards));
  ASSERT_EQ(cached.code, 0) << cached.err;
  EXPECT_THAT(cached.out, HasSubstr("vision: cached features (tower skipped)"));
  EXPECT_THAT(cached.out, HasSubstr("| GFLOP per step (vision / forward / backward) | 0.00 / "));
  EXPECT_THAT(cached.out, HasSubstr("| vision tower | 0.0000 |"));
}

// A train.bf16 cache (the bf16-cast tower's hash): the steps use it, and the bf16-against-fp32
// deviation runs on synthetic inputs (the fp32 tower would refuse that cache as stale).
TEST(BenchCli, Bf16CachedFeaturesAndItsDeviation) {
  const auto shards = medium_shards(test::temp_dir("bench_cli_cache_bf16"));
  ASSERT_EQ(cache_features(shards, "--set train.bf16=true"), 0);
  const auto r = bench(fmt::format("--mode score --steps 1 --set bench.warmup=0 --set train.bf16=true --shards {}", shards));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("vision: cached features (tower skipped)"));
  EXPECT_THAT(r.out, HasSubstr("bf16 against fp32"));
}

// train.bf16 reports its deviation from fp32 on the same weights and inputs: small, not zero.
// With LoRA dropout (the MotIF recipe's 0.05) both runs draw the same masks: otherwise the
// gradients differ by the masks, not the precision (12.8% instead of 0.8% at medium-336).
TEST(BenchCli, Bf16ReportsItsDeviationFromFp32) {
  // (max |Δ answer logit|, gradient relative error) of a bf16 bench with `extra`.
  const auto deviation = [](const std::string& extra) {
    const auto r = bench("--mode score --steps 1 --set bench.warmup=0 --set train.bf16=true --set lora.dropout=0.05 " + extra);
    EXPECT_EQ(r.code, 0) << r.err;
    std::smatch m;
    EXPECT_TRUE(std::regex_search(r.out, m, std::regex(R"(bf16 against fp32 .*max \|Δ answer logit\| ([0-9.e-]+) .*)"
                                                       R"(gradient relative error ([0-9.e-]+))")))
        << r.out;
    return m.empty() ? std::pair{-1.0, -1.0} : std::pair{std::stod(m[1]), std::stod(m[2])};
  };
  const auto [logit, grad] = deviation("");
  EXPECT_GT(logit, 0.0);
  EXPECT_LT(logit, 0.5);
  EXPECT_GT(grad, 0.0);
  EXPECT_LT(grad, 0.05);  // 0.9% measured; 11.6% with unmatched dropout masks
  // train.bf16_lora's step is the one compared: its gradients move (B = 0 leaves the logits alone).
  const auto [logit_lora, grad_lora] = deviation("--set train.bf16_lora=true");
  EXPECT_EQ(logit_lora, logit);
  EXPECT_NE(grad_lora, grad);
  EXPECT_LT(grad_lora, 0.05);
}

// Under motif launch: training steps all-reduce their gradients; rank 0 alone reports, with the
// all-reduce's bytes, time and share, and the world's samples/s.
TEST(BenchCli, DataParallelTrainingReportsTheAllReduce) {
  std::string out;
  ASSERT_EQ(test::run_command(fmt::format("cd {} && MOTIF_THREADS=1 {} launch --nproc-per-node 2 --master-port {} -- "
                                          "bench --config {} --set bench.peak_seconds=0.05 --mode train --steps 1",
                                          test::repo_root(), test::motif_binary(), test::free_port(), medium_config()),
                              &out),
            0)
      << out;
  EXPECT_THAT(out, HasSubstr("| data-parallel | 2 ranks; all-reduce "));
  EXPECT_THAT(out, HasSubstr("| all-reduce | "));
  EXPECT_THAT(out, ::testing::ContainsRegex("\\| all-reduce probe \\| 268 MB in [0-9.]+ s = [0-9]+ MB/s"));
  EXPECT_THAT(out, Not(HasSubstr("[rank 1] motif bench")));
  const std::regex rows("\\| samples/s \\(prompts\\) \\|");
  EXPECT_EQ(std::distance(std::sregex_iterator(out.begin(), out.end(), rows), std::sregex_iterator()), 1)
      << "one report, rank 0's";
  // The share of the peak is the world's achieved rate over the world's peak (rank 0's × 2).
  std::smatch peak, achieved;
  ASSERT_TRUE(std::regex_search(out, peak, std::regex("peak between the steps \\(ratios use it\\): ([0-9.]+) GFLOP/s")))
      << out;
  ASSERT_TRUE(std::regex_search(out, achieved, std::regex("\\| achieved \\| ([0-9.]+) GFLOP/s = ([0-9.]+)% of")))
      << out;
  EXPECT_NEAR(std::stod(achieved[2]), 100 * std::stod(achieved[1]) / std::stod(peak[1]), 0.2) << out;
}

// The bf16 LoRA branch beside the fp32 one (train.bf16: the branch only differs on bf16 frozen
// weights): same FLOPs, its own row, for scoring (A and B rounded) and for training
// (train.bf16_lora); without --lora-dtype training runs as configured. fp32 weights (scoring: the
// adapter merged; training: no bf16 GEMM to join) and unknown names are clear errors before any step.
TEST(BenchCli, Bf16LoraBranchRunsBesideTheFp32One) {
  const auto r = bench("--mode train,score --lora-dtype f32,bf16 --steps 1 --set bench.warmup=0 --set train.bf16=true "
                       "--no-bf16-deviation");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("| score shared-prefix | "));
  EXPECT_THAT(r.out, HasSubstr("| score shared-prefix (bf16 LoRA branch) | "));
  EXPECT_THAT(r.out, HasSubstr("| train shared-prefix | "));
  EXPECT_THAT(r.out, HasSubstr("| train shared-prefix (bf16 LoRA branch) | "));
  EXPECT_THAT(r.out, HasSubstr("| bf16 | bf16 LoRA branch | "));
  const auto configured = bench("--mode train --steps 1 --set bench.warmup=0 --set train.bf16=true "
                                "--set train.bf16_lora=true --no-bf16-deviation");
  ASSERT_EQ(configured.code, 0) << configured.err;
  EXPECT_THAT(configured.out, HasSubstr("| bf16 LoRA branch | "));
  const auto fp32 = bench("--mode score --lora-dtype bf16 --steps 1 --set bench.warmup=0");
  EXPECT_NE(fp32.code, 0);
  EXPECT_THAT(fp32.err, HasSubstr("merged"));
  const auto fp32_train = bench("--mode train --lora-dtype bf16 --steps 1");
  EXPECT_NE(fp32_train.code, 0);
  EXPECT_THAT(fp32_train.err, HasSubstr("needs train.bf16: true"));
  const auto bad = bench("--mode score --lora-dtype f16 --steps 1");
  EXPECT_NE(bad.code, 0);
  EXPECT_THAT(bad.err, HasSubstr("--lora-dtype"));
}

TEST(BenchCli, UnknownModeIsAClearError) {
  const auto r = bench("--mode train,fly --steps 1");
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.err, HasSubstr("expected train or score, got fly"));
}

}  // namespace
}  // namespace motif
