#include "bench/bench.h"

#include <sys/resource.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <optional>

#include "bench/gemm_peak.h"
#include "bench/op_profile.h"
#include "common/error.h"
#include "common/log.h"
#include "common/memory_usage.h"
#include "data/pair_stream.h"
#include "kernels/batch_invariant.h"
#include "kernels/blas_gemm.h"
#include "kernels/fused_or_reference.h"
#include "kernels/gemm_profile.h"
#include "kernels/threads.h"
#include "kernels/vector_math.h"
#include "model/attention.h"
#include "model/shared_prefix.h"
#include "train/feature_cache.h"
#include "train/data_parallel.h"
#include "train/optimizer.h"
#include "train/session.h"
#include "train/step.h"

namespace motif::bench {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// One step's inputs, built as the trainer builds them: shared-prefix groups, or full prompts.
struct StepInputs {
  train::GroupBatch groups;  // shared prefix
  train::Batch prompts;      // plain / unshared: every prompt with its image
};

// Synthetic prompts: [BOS, a tokens, <image>, prefix rest] ++ continuation, random text ids and
// random 0/1 answers; images random, or from --shards (their cached tower features when present).
class InputMaker {
 public:
  InputMaker(const model::LlavaConfig& c, const BenchSettings& b, int64_t group, bool share,
             const std::string& shards, const data::FeatureCachePolicy& features)
      : c_(c), b_(b), group_(group), share_(share) {
    gen_ = at::make_generator<at::CPUGeneratorImpl>(1234);
    if (!shards.empty()) {
      data::PairStreamOptions o;
      o.mode = data::StreamMode::kGroups;
      o.shuffle = false;
      o.even_split = false;
      o.features = features;
      stream_ = std::make_unique<data::PairStream>(shards, o);
      stream_->start_epoch(0);
    }
  }

  // True when the shards carry this model's cached tower features (the steps skip the tower).
  bool cached_features() const { return stream_ && stream_->uses_feature_cache(); }

  int64_t images() const { return group_ > 0 ? b_.groups * (share_ ? 1 : group_) : b_.batch; }
  int64_t rows() const { return group_ > 0 ? b_.groups * group_ : b_.batch; }

  StepInputs next() {
    const int64_t image_count = group_ > 0 ? b_.groups : b_.batch;
    StepInputs in;
    at::Tensor features;
    auto distinct = next_images(image_count, &features);  // one per group or per prompt (plain)
    const int64_t rows_n = rows();
    std::vector<at::Tensor> prefixes;
    for (int64_t i = 0; i < image_count; ++i) prefixes.push_back(prefix_ids());
    auto conts = random_ids({rows_n, b_.continuation_tokens});
    auto group_of_row = group_ > 0 ? at::arange(b_.groups, at::kLong).repeat_interleave(group_)
                                   : at::arange(rows_n, at::kLong);
    const auto answers = at::randint(0, 2, {rows_n}, gen_, at::kLong);
    if (group_ > 0 && share_) {
      auto& g = in.groups.inputs;
      g.pixel_values = distinct;  // undefined with cached features
      g.vision_features = features;
      g.prefix_ids = at::stack(prefixes);
      g.prefix_mask = at::ones_like(g.prefix_ids);
      g.continuation_ids = conts;
      g.continuation_mask = at::ones_like(conts);
      g.group_of_row = group_of_row;
      g.logit_positions = at::full({rows_n}, b_.continuation_tokens - 1, at::kLong);
      in.groups.answer_labels = answers;
      return in;
    }
    // every prompt carries its image
    auto& p = in.prompts.inputs;
    if (features.defined()) {
      p.vision_features = features.index_select(0, group_of_row);
    } else {
      p.pixel_values = distinct.index_select(0, group_of_row);
    }
    p.input_ids = at::cat({at::stack(prefixes).index_select(0, group_of_row), conts}, 1);
    p.attention_mask = at::ones_like(p.input_ids);
    // LLaVA's loss supervises the last three tokens ("▁", the digit, "</s>").
    const int64_t len = p.input_ids.size(1);
    p.labels = at::full_like(p.input_ids, c_.ignore_index);
    p.labels.narrow(1, len - 3, 3).copy_(p.input_ids.narrow(1, len - 3, 3));
    const int64_t last = b_.prefix_tokens + c_.image_tokens() - 1 + b_.continuation_tokens - 1;
    in.prompts.answer_positions = at::full({rows_n}, last, at::kLong);
    in.prompts.answer_labels = answers;
    return in;
  }

 private:
  at::Tensor random_ids(at::IntArrayRef shape) {
    const int64_t hi = std::min(c_.text.vocab_size, c_.image_token_index > 0 ? c_.image_token_index : c_.text.vocab_size);
    auto ids = at::randint(3, hi, shape, gen_, at::kLong);
    if (c_.pad_token_id >= 0) ids.masked_fill_(ids == c_.pad_token_id, 3);
    return ids;
  }

  at::Tensor prefix_ids() {
    auto p = random_ids({b_.prefix_tokens});
    p[0] = 1;                                            // BOS
    p[std::max<int64_t>(1, b_.prefix_tokens / 3)] = c_.image_token_index;
    return p;
  }

  // n images as pixels [n, 3, S, S]; with cached features, those instead in *features [n, P, Dv].
  at::Tensor next_images(int64_t n, at::Tensor* features) {
    const int64_t s = c_.vision.image_size;
    if (!stream_) return at::randn({n, 3, s, s}, gen_);
    std::vector<at::Tensor> out;
    while (static_cast<int64_t>(out.size()) < n) {
      auto g = stream_->next_group();
      if (!g) {
        stream_->start_epoch(++epoch_);
        continue;
      }
      if (cached_features()) {
        out.push_back(train::features_tensor(g->features));
        continue;
      }
      out.push_back(train::model_pixel_values(g->image, s));
    }
    if (cached_features()) {
      *features = at::stack(out);
      return {};
    }
    return at::stack(out);
  }

  model::LlavaConfig c_;
  BenchSettings b_;
  int64_t group_;
  bool share_;
  at::Generator gen_;
  std::unique_ptr<data::PairStream> stream_;
  int epoch_ = 0;
};

int64_t peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<int64_t>(u.ru_maxrss) / 1024;  // KiB on Linux
}

}  // namespace

namespace {

// A variant's kernel label as the report says it, between `open` and `close`: nothing for the
// fused set, "reference kernels", "without rope".
std::string kernels_note(const std::string& label, const char* open, const char* close = "") {
  if (label == "fused") return "";
  return open + (label == "reference" ? std::string("reference kernels") : label) + close;
}

// What one step computed, for comparing precisions on the same inputs.
struct StepProbe {
  at::Tensor logits;               // [R, V] fp32
  double loss = 0;
  std::vector<at::Tensor> grads;   // per trainable tensor (fp32 masters), before the optimizer
};

// The run config a variant opens its session with: training's LoRA branch as the variant says.
train::TrainConfig variant_run_config(const BenchConfig& bench_config, bool train, bool bf16_lora) {
  auto run = bench_config.run;
  run.train.bf16_lora = train && bf16_lora;
  return run;
}

// One measured variant (mode × sharing): its own session, optimizer and inputs, stepped in turn
// with the others so that every variant sees the same machine.
class VariantRunner {
 public:
  VariantRunner(const BenchConfig& bench_config, const BenchOptions& opt, const std::string& mode, bool share,
                KernelSet kernels = KernelSet::all_fused(), bool batch_invariant = false, bool bf16_lora = false)
      : train_(mode == "train"),
        kernels_(kernels),
        batch_invariant_(batch_invariant),
        session_(train::open_session(variant_run_config(bench_config, train_, bf16_lora))) {
    const auto& config = bench_config.run;
    const auto& b = bench_config.bench;
    group_ = opt.group >= 0 ? opt.group : b.group;
    train::select_trainable(session_);
    auto& model = session_.model;
    const auto& mc = session_.model_config;
    // The optimizer and loss `motif train` uses.
    optimizer_ = std::make_unique<train::TrainingOptimizer>(session_, config.optim);
    loss_ = train::loss_settings(config, *session_.builder);
    if (train_) {
      model->train();
      result_.frozen_weights = train::frozen_weights_to_heap(session_);  // as motif train
    } else {
      train::prepare_for_scoring(session_);  // as motif eval/score/rank: LoRA merged into fp32 weights
      result_.frozen_weights = train::frozen_weights_to_heap(session_);  // as motif eval and serve
      if (bf16_lora) train::score_with_bf16_lora(session_, "bench --lora-dtype bf16");
    }
    const auto policy = opt.shards.empty() ? data::FeatureCachePolicy{}
                                           : train::feature_cache_policy(model, data::FeatureCacheUse::kAuto);
    maker_ = std::make_unique<InputMaker>(mc, b, group_, share, opt.shards, policy);
    auto& r = result_;
    r.threads = configured_threads();
    r.aten_threads = aten_threads();
    r.mode = mode;
    r.layout = group_ == 0 ? "plain" : (share ? "shared-prefix" : "unshared groups");
    r.kernels = kernels.label();
    const auto add_kernels_label = [&r](const char* what) {  // beside the kernel set, or instead of plain "fused"
      r.kernels = (r.kernels == "fused" ? "" : r.kernels + ", ") + what;
    };
    if (batch_invariant) add_kernels_label("batch-invariant products");
    if (bf16_lora) add_kernels_label("bf16 LoRA branch");
    r.precision = config.train.bf16 ? "bf16" : "fp32";
    r.images_per_step = maker_->images();
    r.prompts_per_step = maker_->rows();
    const int64_t sequence = b.prefix_tokens + mc.image_tokens() + b.continuation_tokens;
    r.tokens_per_step = r.prompts_per_step * sequence;
    auto& sh = r.shape;
    sh.images = r.images_per_step;
    sh.rows = r.prompts_per_step;
    sh.shared_prefix = group_ > 0 && share;
    sh.sequence = sequence;
    sh.groups = b.groups;
    sh.prefix = b.prefix_tokens + mc.image_tokens();
    sh.continuation = b.continuation_tokens;
    sh.backward = train_;
    sh.lora_rank = session_.adapter && !session_.adapter->merged() ? session_.adapter->config().r : 0;
    sh.language_model_trainable = config.trainable.language_model;
    // Causal self-attention runs in row blocks (the prefix; plain prompts' full sequences); the
    // activations are fp32 under train.bf16 too.
    const bool blocks = kernels.fused(Kernel::causal_blocks);
    sh.causal_blocks = blocks ? model::causal_blocks(sh.shared_prefix ? sh.prefix : sequence) : 1;
    sh.recompute_layers = train_ && config.train.gradient_checkpointing;
    r.flops = count_step_flops(mc, sh);
    r.cached_features = maker_->cached_features();
    if (r.cached_features) r.flops.vision = 0;  // the tower does not run
    if (train_ && opt.world != nullptr) {
      averager_ = std::make_unique<train::GradientAverager>(*opt.world, session_.trainable);
      r.world_size = opt.world->size();
      r.all_reduce_bytes = averager_->bytes_per_step();
    }
  }

  PhaseSeconds step(StepProbe* probe = nullptr) {
    set_kernels(kernels_);  // the thread policy follows (oneDNN or not)
    ScopedBatchInvariantProducts invariant(batch_invariant_);
    auto& model = session_.model;
    PhaseSeconds p;
    auto t = Clock::now();
    const auto in = maker_->next();
    p.data = seconds_since(t);
    std::optional<c10::InferenceMode> inference;  // scoring: as motif eval/score/rank run it
    if (!train_) inference.emplace();
    t = Clock::now();
    const auto tower_done = [&] {
      p.vision = seconds_since(t);
      t = Clock::now();
    };
    // The training step's own forward and loss (train/step.h).
    const auto out = result_.shape.shared_prefix ? train::forward_and_loss(*model, in.groups, loss_, tower_done)
                                                 : train::forward_and_loss(*model, in.prompts, loss_, tower_done);
    const double loss_value = out.loss.item<double>();
    p.forward = seconds_since(t);
    if (probe != nullptr) {
      if (out.answer_logits.defined()) probe->logits = out.answer_logits.detach().clone();
      probe->loss = loss_value;
    }
    if (train_) {
      t = Clock::now();
      out.loss.backward();
      p.backward = seconds_since(t);
      if (probe != nullptr) {
        for (const auto& [name, param] : session_.trainable) {
          probe->grads.push_back(param.grad().defined() ? param.grad().detach().clone() : at::zeros_like(param));
        }
      }
      if (averager_) {
        averager_->average(loss_value);
        p.all_reduce = averager_->last_seconds();
      }
      t = Clock::now();
      optimizer_->step();
      p.optimizer = seconds_since(t);
    }
    return p;
  }

  BenchResult& result() { return result_; }

 private:
  bool train_;
  KernelSet kernels_;
  bool batch_invariant_;
  int64_t group_ = 0;
  train::Session session_;
  std::unique_ptr<train::TrainingOptimizer> optimizer_;
  train::LossSettings loss_;
  std::unique_ptr<InputMaker> maker_;
  std::unique_ptr<train::GradientAverager> averager_;  // data-parallel training only
  BenchResult result_;
};

// bf16 (frozen weights) against fp32 on the same weights and the same first-step inputs.
// On synthetic inputs: a feature cache in --shards belongs to one of the two towers (train.bf16
// casts the tower's weights), and the other run would refuse it as stale.
Bf16Deviation measure_bf16_deviation(const BenchConfig& config, const BenchOptions& options) {
  BenchConfig fp32 = config;
  fp32.run.train.bf16 = false;
  fp32.run.train.bf16_lora = false;  // the fp32 reference branch too
  BenchOptions opt = options;
  opt.shards.clear();
  opt.world = nullptr;  // one process's two precisions
  VariantRunner bf16_run(config, opt, "train", opt.share, KernelSet::all_fused(), false, config.run.train.bf16_lora),
      fp32_run(fp32, opt, "train", opt.share);
  // LoRA dropout draws its masks from the global generator: the same seed before each step gives
  // both runs the same masks, so the difference is the precision's alone.
  StepProbe a, b;
  at::manual_seed(config.run.train.seed);
  bf16_run.step(&a);
  at::manual_seed(config.run.train.seed);
  fp32_run.step(&b);
  Bf16Deviation d;
  if (a.logits.defined() && b.logits.defined()) {  // the answer loss's logits (not the llava loss)
    d.max_logit_diff = (a.logits - b.logits).abs().max().item<double>();
    d.max_abs_logit = b.logits.abs().max().item<double>();
    d.max_prob_diff = (at::softmax(a.logits, -1) - at::softmax(b.logits, -1)).abs().max().item<double>();
  }
  d.loss_diff = std::abs(a.loss - b.loss);
  double diff2 = 0, ref2 = 0;
  for (size_t i = 0; i < a.grads.size() && i < b.grads.size(); ++i) {
    diff2 += (a.grads[i] - b.grads[i]).pow(2).sum().item<double>();
    ref2 += b.grads[i].pow(2).sum().item<double>();
  }
  d.grad_relative_error = ref2 > 0 ? std::sqrt(diff2 / ref2) : 0.0;
  return d;
}

std::vector<std::string> split_modes(const std::string& list) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : list + ",") {
    if (ch == ',') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else if (ch != ' ') {
      cur += ch;
    }
  }
  MOTIF_CHECK(!out.empty(), "bench --mode: expected train, score or a list like train,score; got '{}'", list);
  for (const auto& mode : out) {
    MOTIF_CHECK(mode == "train" || mode == "score", "bench --mode: expected train or score, got {}", mode);
  }
  return out;
}

// Seconds one all-reduce of `bytes` of fp32 takes in GradientAverager's buckets (the best of 3),
// on every rank.
double time_all_reduce(distributed::ProcessGroup& group, int64_t bytes) {
  constexpr int64_t kBucket = train::kGradientBucketBytes;
  std::vector<at::Tensor> buckets;
  for (int64_t left = bytes; left > 0; left -= kBucket) buckets.push_back(at::ones({std::min(left, kBucket) / 4}));
  double best = 1e30;
  for (int round = 0; round < 3; ++round) {
    group.barrier();
    const auto t = Clock::now();
    group.all_reduce_sum(buckets);
    best = std::min(best, seconds_since(t));
  }
  return best;
}

}  // namespace

std::vector<BenchResult> run_bench(const BenchConfig& bench_config, const BenchOptions& opt) {
  const auto& config = bench_config.run;
  const auto& b = bench_config.bench;
  const int64_t steps = opt.steps > 0 ? opt.steps : b.steps;
  const auto modes = split_modes(opt.mode);
  // Kernel names first: a typo fails before the peak measurement.
  std::vector<KernelSet> kernel_sets{KernelSet::all_fused()};
  if (opt.with_reference_kernels) kernel_sets.push_back(KernelSet::all_reference());
  for (const auto& name : opt.without_kernels) kernel_sets.push_back(KernelSet::without(kernel_from_name(name)));
  // The variants (mode, sharing, LoRA branch) too.
  struct Variant {
    std::string mode;
    bool share, bf16_lora;
  };
  for (const auto& lora : opt.lora_dtypes) {
    MOTIF_CHECK(lora == "f32" || lora == "bf16", "bench --lora-dtype: expected f32, bf16 or f32,bf16; got {}", lora);
  }
  std::vector<Variant> variants;
  for (const auto& mode : modes) {
    // Without --lora-dtype: training's branch as configured (train.bf16_lora), scoring's fp32.
    const bool train = mode == "train";
    auto lora_dtypes = opt.lora_dtypes;
    if (lora_dtypes.empty()) lora_dtypes = {train && config.train.bf16_lora ? "bf16" : "f32"};
    for (const auto& lora : lora_dtypes) {
      const bool bf16_lora = lora == "bf16";
      if (bf16_lora && train && !config.train.bf16) {
        throw ConfigError("bench --lora-dtype bf16: training's bf16 LoRA branch (train.bf16_lora) needs train.bf16: true");
      }
      variants.push_back({mode, opt.share, bf16_lora});
      if (opt.with_unshared && opt.share) variants.push_back({mode, false, bf16_lora});
    }
  }
  configure_threads(static_cast<int>(config.train.threads), config.train.bf16);  // as the sessions will
  log_info("bench: measuring the GEMM peak (fp32, bf16) on {} threads", configured_threads());
  const auto fp32_peak = measure_gemm_peak(at::kFloat, b.peak_seconds);
  const double fp32 = fp32_peak.gflops;
  const auto bf16_peak = measure_gemm_peak(at::kBFloat16, b.peak_seconds);
  const double bf16 = bf16_peak.gflops;

  std::optional<Bf16Deviation> deviation;
  if (config.train.bf16 && opt.bf16_deviation && opt.world == nullptr) {
    log_info("bench: bf16 against fp32 on the first step's inputs");
    deviation = measure_bf16_deviation(bench_config, opt);
  }
  std::vector<std::unique_ptr<VariantRunner>> runners;
  for (const bool invariant : {false, true}) {
    if (invariant && !opt.with_batch_invariant) break;
    for (const auto& k : kernel_sets) {
      for (const auto& v : variants) {
        runners.push_back(std::make_unique<VariantRunner>(bench_config, opt, v.mode, v.share, k, invariant, v.bf16_lora));
      }
    }
  }
  std::vector<PhaseSeconds> totals(runners.size());
  OpProfile profile;
  // The machine's speed drifts during a run (±15%): the peak of the precision used is measured
  // again in a short window after every measured round of steps, and the ratios use their mean.
  const auto precision = config.train.bf16 ? at::kBFloat16 : at::kFloat;
  std::vector<double> round_peaks;
  if (opt.profile) gemm_profile::clear();  // the GEMM table is process-wide: this run's only
  for (int64_t step = 0; step < b.warmup + steps; ++step) {
    for (size_t v = 0; v < runners.size(); ++v) {
      // The profile covers the first variant's measured steps only.
      const bool profiled = opt.profile && v == 0 && step >= b.warmup;
      if (profiled) profile.start(), gemm_profile::start();
      const auto p = runners[v]->step();
      if (profiled) profile.stop(), gemm_profile::stop();
      if (step < b.warmup) continue;
      auto& total = totals[v];
      total.data += p.data, total.vision += p.vision, total.forward += p.forward;
      total.backward += p.backward, total.all_reduce += p.all_reduce, total.optimizer += p.optimizer;
      const int64_t done = step - b.warmup + 1;
      const auto& r = runners[v]->result();
      log_info("bench step {}/{} ({} {}{}): {:.3f} s ({:.2f} samples/s so far)", done, steps, r.mode, r.layout,
               kernels_note(r.kernels, ", "),
               p.total(), static_cast<double>(done * r.prompts_per_step) / total.total());
    }
    if (step >= b.warmup) {
      set_kernels(KernelSet::all_fused());
      round_peaks.push_back(measure_gemm_peak(precision, b.peak_seconds / 6).gflops);
    }
  }
  set_kernels(KernelSet::all_fused());
  constexpr int64_t kProbeBytes = int64_t{256} << 20;
  const double probe_seconds = opt.world != nullptr ? time_all_reduce(*opt.world, kProbeBytes) : 0.0;
  double peak_between = 0;
  for (const double g : round_peaks) peak_between += g / static_cast<double>(round_peaks.size());
  std::vector<BenchResult> out;
  const double n = static_cast<double>(steps);
  for (size_t v = 0; v < runners.size(); ++v) {
    auto r = runners[v]->result();
    const auto& total = totals[v];
    r.gemm_fp32_gflops = fp32;
    r.gemm_fp32_blas_gflops = fp32_peak.blas_gflops;
    r.gemm_fp32_onednn_gflops = fp32_peak.onednn_gflops;
    r.gemm_bf16_gflops = bf16;
    r.gemm_bf16_aten_gflops = bf16_peak.blas_gflops;
    r.gemm_bf16_kernel_gflops = bf16_peak.onednn_gflops;
    r.native_bf16 = native_bf16_gemm();
    r.steps = steps;
    r.seconds = {total.data / n,     total.vision / n,     total.forward / n,
                 total.backward / n, total.all_reduce / n, total.optimizer / n};
    const double step_s = r.seconds.total();
    const double world = static_cast<double>(r.world_size);  // every rank steps as rank 0 does
    r.samples_per_s = world * static_cast<double>(r.prompts_per_step) / step_s;
    r.tokens_per_s = world * static_cast<double>(r.tokens_per_step) / step_s;
    r.achieved_gflops = world * r.flops.total() / step_s / 1e9;
    r.peak_between_steps = world * peak_between;
    r.peak_between_min = world * *std::min_element(round_peaks.begin(), round_peaks.end());
    r.peak_between_max = world * *std::max_element(round_peaks.begin(), round_peaks.end());
    r.peak_fraction = r.achieved_gflops / r.peak_between_steps;  // both the world's
    r.peak_rss_mb = peak_rss_mb();
    r.huge_pages_mb = anonymous_huge_pages_kib() / 1024;
    if (opt.world != nullptr) {
      r.probe_bytes = kProbeBytes;
      r.probe_seconds = probe_seconds;
    }
    r.bf16_deviation = deviation;
    if (opt.profile && v == 0) {
      r.op_table = profile.table(steps) + "\nBy input shapes:\n" + profile.shapes_table(steps, 60);
      r.gemm_table = gemm_profile::table(steps, 40);
    }
    out.push_back(std::move(r));
  }
  return out;
}

std::string bench_report(const BenchResult& r) {
  std::string out;
  auto line = [&](const std::string& s) { out += s + "\n"; };
  const std::string layout =
      r.layout == "plain" ? fmt::format("plain ({} prompts, one image each)", r.prompts_per_step)
      : r.layout == "shared-prefix"
          ? fmt::format("shared-prefix ({} image(s) x {} prompts)", r.images_per_step, r.prompts_per_step / std::max<int64_t>(1, r.images_per_step))
          : fmt::format("unshared groups ({} prompts as full sequences, {} images)", r.prompts_per_step, r.images_per_step);
  line(fmt::format("motif bench: mode {} | {} | {}{}{} | {} threads (ATen ops {}) | vector kernels {} | {} steps | vision: {}",
                   r.mode, layout, r.precision, r.shape.recompute_layers ? " | checkpointed layers (recompute counted)" : "",
                   kernels_note(r.kernels, " | "), r.threads, r.aten_threads,
                   vec::isa_name(vec::isa()), r.steps, r.cached_features ? "cached features (tower skipped)" : "tower on pixels"));
  const std::string fp32_engines =
      r.gemm_fp32_onednn_gflops > 0
          ? fmt::format(" (oneDNN {:.1f}, at::mm/BLAS {:.1f})", r.gemm_fp32_onednn_gflops, r.gemm_fp32_blas_gflops)
          : "";
  const std::string bf16_engines =
      r.gemm_bf16_kernel_gflops > 0
          ? fmt::format(" (fp32 x bf16 weights {} {:.1f}, at::mm {:.1f})", r.native_bf16 ? "oneDNN" : "widened to fp32",
                        r.gemm_bf16_kernel_gflops, r.gemm_bf16_aten_gflops)
          : "";
  line(fmt::format("GEMM peak (measured in this run): fp32 {:.1f} GFLOP/s{} | bf16 {:.1f} GFLOP/s{}", r.gemm_fp32_gflops,
                   fp32_engines, r.gemm_bf16_gflops, bf16_engines));
  line(fmt::format("{} peak between the steps (ratios use it): {:.1f} GFLOP/s, mean of {} windows ({:.1f}–{:.1f})",
                   r.precision, r.peak_between_steps, r.steps, r.peak_between_min, r.peak_between_max));
  line("");
  line("| metric | value |");
  line("| :--- | ---: |");
  line(fmt::format("| samples/s (prompts) | {:.2f} |", r.samples_per_s));
  line(fmt::format("| tokens/s (prompt tokens, image tokens included) | {:.0f} |", r.tokens_per_s));
  line(fmt::format("| step time | {:.3f} s |", r.seconds.total()));
  line(fmt::format("| GFLOP per step (vision / forward / backward) | {:.2f} / {:.2f} / {:.2f} |",
                   r.flops.vision / 1e9, r.flops.forward / 1e9, r.flops.backward / 1e9));
  line(fmt::format("| achieved | {:.1f} GFLOP/s = {:.1f}% of the {} peak |", r.achieved_gflops,
                   100 * r.peak_fraction, r.precision));
  line(fmt::format("| peak RSS | {} MB |", r.peak_rss_mb));
  if (!r.heap_pages.empty()) line(fmt::format("| heap | {}, {} MB on huge pages after the steps |", r.heap_pages, r.huge_pages_mb));
  if (!r.frozen_weights.empty()) line(fmt::format("| frozen decoder weights | {} |", r.frozen_weights));
  if (r.world_size > 1) {
    line(fmt::format("| data-parallel | {} ranks; all-reduce {:.2f} MB of fp32 gradients per step in {:.4f} s "
                     "({:.1f}% of the step, {:.0f} MB/s); rates are the world's, the peak rank 0's × {} |",
                     r.world_size, static_cast<double>(r.all_reduce_bytes) / 1e6, r.seconds.all_reduce,
                     100 * r.seconds.all_reduce / std::max(r.seconds.total(), 1e-12),
                     static_cast<double>(r.all_reduce_bytes) / 1e6 / std::max(r.seconds.all_reduce, 1e-12),
                     r.world_size));
    if (r.probe_seconds > 0) {
      const double w = r.world_size;
      line(fmt::format("| all-reduce probe | {:.0f} MB in {:.3f} s = {:.0f} MB/s algorithm bandwidth, {:.0f} MB/s per-rank "
                       "traffic (a ring moves 2(w−1)/w of it) |",
                       static_cast<double>(r.probe_bytes) / 1e6, r.probe_seconds,
                       static_cast<double>(r.probe_bytes) / 1e6 / r.probe_seconds,
                       2 * (w - 1) / w * static_cast<double>(r.probe_bytes) / 1e6 / r.probe_seconds));
    }
  }
  line("");
  line("| phase | s/step | share |");
  line("| :--- | ---: | ---: |");
  const double t = std::max(r.seconds.total(), 1e-12);
  auto phase = [&](const char* name, double s) { line(fmt::format("| {} | {:.4f} | {:.1f}% |", name, s, 100 * s / t)); };
  phase("data wait", r.seconds.data);
  phase("vision tower", r.seconds.vision);
  phase("LLM forward", r.seconds.forward);
  phase("backward", r.seconds.backward);
  if (r.world_size > 1) phase("all-reduce", r.seconds.all_reduce);
  phase("optimizer", r.seconds.optimizer);
  if (!r.op_table.empty()) {
    line("");
    line("Operators by self time (the profiler's own cost inflates small ops):");
    out += r.op_table;
  }
  if (!r.gemm_table.empty()) {
    line("");
    line("Raw GEMMs (gemm_rows: Linear, LoRA, the attention kernels; not in the table above) by shape:");
    out += r.gemm_table;
  }
  return out;
}

std::string bench_report(const std::vector<BenchResult>& results) {
  MOTIF_CHECK(!results.empty(), "bench_report: no results");
  std::string out;
  for (const auto& r : results) out += bench_report(r) + "\n";
  if (results.front().bf16_deviation) {
    const auto& d = *results.front().bf16_deviation;
    out += fmt::format("bf16 against fp32 (same weights, first step's inputs): max |Δ answer logit| {:.3g} (max |logit| "
                       "{:.3g}), max |Δ softmax prob| {:.3g}, |Δ loss| {:.3g}, gradient relative error {:.3g}\n\n",
                       d.max_logit_diff, d.max_abs_logit, d.max_prob_diff, d.loss_diff, d.grad_relative_error);
  }
  if (results.size() > 1) {
    const auto& first = results.front();
    out += fmt::format("Ratios (samples/s over {} {}, steps interleaved in this run):\n\n", first.mode, first.layout);
    // ratio = FLOP ratio × (its share of the peak / the first's share): the FLOP ratio is what a
    // variant reaches at the first's efficiency, and FLOP ratio / the first's share what it would
    // reach at 100% of the peak — no kernel work goes past that.
    out += "| variant | samples/s | ratio | % of peak | GFLOP/sample | FLOP ratio | ratio at 100% of peak |\n"
           "| :--- | ---: | ---: | ---: | ---: | ---: | ---: |\n";
    auto per_sample = [](const BenchResult& r) { return r.flops.total() / std::max<int64_t>(1, r.prompts_per_step); };
    for (const auto& r : results) {
      const double flop_ratio = per_sample(first) / std::max(per_sample(r), 1.0);
      out += fmt::format("| {} {}{} | {:.2f} | {:.2f}x | {:.1f}% | {:.3f} | {:.2f}x | {:.2f}x |\n", r.mode, r.layout,
                         kernels_note(r.kernels, " (", ")"), r.samples_per_s, r.samples_per_s / first.samples_per_s,
                         100 * r.peak_fraction, per_sample(r) / 1e9, flop_ratio,
                         flop_ratio / std::max(first.peak_fraction, 1e-12));
    }
    out += "\nratio = FLOP ratio x (% of peak / the first variant's % of peak).\n\n";
  }
  out += fmt::format("samples_per_s: {:.3f}\n", results.front().samples_per_s);
  return out;
}

}  // namespace motif::bench
