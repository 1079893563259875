#include "train/trainer.h"

#include <torch/torch.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/log.h"
#include "common/runtime.h"
#include "data/pair_stream.h"
#include "lora/adapter_io.h"
#include "model/safetensors.h"
#include "model/shared_prefix.h"
#include "train/detector.h"
#include "train/group_batch.h"
#include "train/feature_cache.h"
#include "train/schedule.h"
#include "train/session.h"

namespace motif::train {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;

std::string format_duration(double seconds) {
  const auto s = static_cast<int64_t>(seconds);
  if (s >= 3600) return fmt::format("{}h{:02}m", s / 3600, (s % 3600) / 60);
  return fmt::format("{}m{:02}s", s / 60, s % 60);
}

std::optional<double> pick_metric(const MetricsTable& table, const std::string& metric) {
  const auto& sc = table.overall.scores;
  if (metric == "precision") return sc.precision;
  if (metric == "recall") return sc.recall;
  if (metric == "accuracy") return sc.accuracy;
  return sc.f1;
}

class Trainer {
 public:
  Trainer(TrainConfig config, std::string run_dir)
      : session_(open_session(config)), run_dir_(std::move(run_dir)) {
    configure_threads(static_cast<int>(session_.config.train.threads), session_.config.train.bf16);
    at::manual_seed(session_.config.train.seed);
    select_trainable(session_);
    for (auto& [name, t] : session_.trainable) trainable_tensors_.push_back(t);
    build_optimizer();
    data::PairStreamOptions so;
    so.split = cfg().data.train_split;
    so.seed = cfg().train.seed;
    so.shuffle_buffer = static_cast<int>(cfg().data.shuffle_buffer);
    so.mode = groups() ? data::StreamMode::kGroups : data::StreamMode::kPairs;
    feature_cache_ = feature_cache_policy(session_);
    so.features = feature_cache_;
    stream_ = std::make_unique<data::PairStream>(cfg().data.shards, so);
    stream_->start_epoch(0);
    const int64_t per_step = cfg().train.batch_size * cfg().train.grad_accum;
    MOTIF_CHECK(stream_->size() > 0, "{}: no \"{}\" {} in the shards", cfg().data.shards,
                cfg().data.train_split, groups() ? "groups" : "pairs");
    steps_per_epoch_ = std::max<int64_t>(1, stream_->size() / per_step);
    total_steps_ = cfg().train.max_steps > 0 ? cfg().train.max_steps : cfg().train.epochs * steps_per_epoch_;
  }

  const TrainConfig& cfg() const { return session_.config; }
  bool groups() const { return session_.config.train.batch_mode == "groups"; }

  void restore_latest() {
    const auto latest = latest_checkpoint();
    MOTIF_CHECK(!latest.empty(), "{}: no checkpoint to resume from", run_dir_);
    const auto state = nlohmann::json::parse(read_text_file(latest + "/state.json"));
    step_ = state.at("step").get<int64_t>();
    epoch_ = state.at("epoch").get<int>();
    if (state.contains("best_metric") && !state.at("best_metric").is_null()) {
      best_metric_ = state.at("best_metric").get<double>();
    }
    stream_->restore(data::StreamState::from_json(state.at("stream").dump()));
    auto tensors = model::SafetensorsFile::open(latest + "/trainable.safetensors");
    at::NoGradGuard no_grad;
    for (auto& [name, t] : session_.trainable) {
      MOTIF_CHECK(tensors->contains(name), "{}/trainable.safetensors: missing \"{}\"", latest, name);
      t.copy_(tensors->tensor(name));
    }
    auto generator = at::detail::getDefaultCPUGenerator();
    generator.set_state(tensors->tensor("rng.cpu").clone());
    torch::serialize::InputArchive archive;
    archive.load_from(latest + "/optimizer.pt");
    optimizer_->load(archive);
    log_info("resumed {} at step {}/{} (epoch {})", run_dir_, step_, total_steps_, epoch_);
  }

  TrainResult run() {
    std::ofstream log(run_dir_ + "/metrics.jsonl", std::ios::app);
    const auto t0 = Clock::now();
    const int64_t start_step = step_;
    double loss_value = 0.0;
    log_info("training {} steps ({} per epoch), batch {} x accum {}, {} trainable tensors", total_steps_,
             steps_per_epoch_, cfg().train.batch_size, cfg().train.grad_accum, session_.trainable.size());
    while (step_ < total_steps_) {
      set_learning_rates();
      session_.model->train();
      loss_value = 0.0;
      for (int64_t micro = 0; micro < cfg().train.grad_accum; ++micro) {
        at::Tensor loss;
        if (groups()) {
          const auto examples = next_groups(cfg().train.batch_size);
          const auto batch = build_group_batch(*session_.builder, examples);
          loss = group_loss(batch);
          samples_ += batch.answer_labels.size(0);
        } else {
          const auto examples = next_examples(cfg().train.batch_size);
          loss = batch_loss(session_.builder->build(examples));
          samples_ += static_cast<int64_t>(examples.size());
        }
        loss = loss / static_cast<double>(cfg().train.grad_accum);
        loss.backward();
        loss_value += loss.item<double>();
      }
      if (!std::isfinite(loss_value)) {
        const auto last_good = latest_checkpoint();
        throw Error(fmt::format("step {}: loss is {}; stopping. The last good checkpoint is {}", step_ + 1,
                                loss_value, last_good.empty() ? "none" : last_good));
      }
      const double grad_norm =
          cfg().optim.max_grad_norm > 0
              ? torch::nn::utils::clip_grad_norm_(trainable_tensors_, cfg().optim.max_grad_norm)
              : 0.0;
      optimizer_->step();
      optimizer_->zero_grad();
      ++step_;
      const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
      const double samples_per_s = static_cast<double>(samples_) / std::max(elapsed, 1e-9);  // prompts
      const double eta = elapsed / static_cast<double>(step_ - start_step) * static_cast<double>(total_steps_ - step_);
      if (step_ % std::max<int64_t>(1, cfg().train.log_every) == 0 || step_ == total_steps_) {
        log_info("step {}/{} | loss {:.4f} | lr {:.2e} | grad {:.3f} | {:.1f} samples/s | ETA {}", step_,
                 total_steps_, loss_value, current_lr_, grad_norm, samples_per_s, format_duration(eta));
      }
      log << nlohmann::json{{"step", step_}, {"loss", loss_value}, {"lr", current_lr_}, {"grad_norm", grad_norm},
                            {"samples_per_s", samples_per_s}, {"epoch", epoch_}}.dump()
          << "\n";
      log.flush();
      const bool epoch_end = step_ % steps_per_epoch_ == 0;
      const bool eval_now = cfg().eval.every_steps > 0 ? step_ % cfg().eval.every_steps == 0 : epoch_end;
      if (eval_now || step_ == total_steps_) evaluate(log);
      if ((cfg().checkpoint.every_steps > 0 && step_ % cfg().checkpoint.every_steps == 0) ||
          step_ == total_steps_) {
        save_checkpoint();
      }
    }
    if (session_.adapter) {
      lora::save_adapter(run_dir_ + "/adapter", *session_.adapter, session_.model);
    }
    write_trainable(run_dir_ + "/trainable.safetensors", false);
    log_info("done: {} steps, final adapter in {}/adapter", step_, run_dir_);
    return {step_, loss_value, run_dir_};
  }

 private:
  void build_optimizer() {
    std::vector<at::Tensor> main, projector;
    for (auto& [name, t] : session_.trainable) {
      (name.rfind("multi_modal_projector.", 0) == 0 ? projector : main).push_back(t);
    }
    auto options = [&](double lr) {
      auto o = std::make_unique<torch::optim::AdamWOptions>(lr);
      o->betas({cfg().optim.beta1, cfg().optim.beta2}).eps(cfg().optim.eps).weight_decay(cfg().optim.weight_decay);
      return o;
    };
    std::vector<torch::optim::OptimizerParamGroup> groups;
    base_lrs_.clear();
    if (!main.empty()) {
      groups.emplace_back(main, options(cfg().optim.lr));
      base_lrs_.push_back(cfg().optim.lr);
    }
    if (!projector.empty()) {
      groups.emplace_back(projector, options(cfg().optim.projector_lr));
      base_lrs_.push_back(cfg().optim.projector_lr);
    }
    MOTIF_CHECK(!groups.empty(), "nothing to train: check lora.enabled and trainable.*");
    optimizer_ = std::make_unique<torch::optim::AdamW>(std::move(groups), torch::optim::AdamWOptions(cfg().optim.lr));
  }

  // Answer loss: CE over the full vocabulary at the position predicting the digit, optionally
  // weighting positives; llava loss: the model's shifted mean over "▁", digit and </s>.
  at::Tensor batch_loss(const Batch& batch) {
    model::ForwardOptions opts;
    opts.full_logits = false;
    opts.checkpoint_layers = cfg().train.gradient_checkpointing;
    if (cfg().train.loss == "llava") return session_.model->forward(batch.inputs, opts).loss;
    model::LlavaInputs in = batch.inputs;
    in.labels = at::Tensor();
    opts.logit_positions = batch.answer_positions.unsqueeze(1);
    auto logits = session_.model->forward(in, opts).logits.squeeze(1).to(at::kFloat);   // (B, V)
    auto targets = at::where(batch.answer_labels == 1, session_.builder->digit_id(1),
                             session_.builder->digit_id(0));
    return answer_loss(logits, batch.answer_labels);
  }

  // The answer loss of shared-prefix groups: same value as batch_loss on the same pairs.
  at::Tensor group_loss(const GroupBatch& batch) {
    model::SharedPrefixOptions opts;
    opts.checkpoint_layers = cfg().train.gradient_checkpointing;
    auto logits = model::forward_shared_prefix(*session_.model, batch.inputs, opts).logits.to(at::kFloat);
    return answer_loss(logits, batch.answer_labels);
  }

  // logits [B, V] at the answer positions; labels [B] 0/1.
  at::Tensor answer_loss(const at::Tensor& logits, const at::Tensor& labels) {
    auto targets = at::where(labels == 1, session_.builder->digit_id(1), session_.builder->digit_id(0));
    auto per_sample = at::cross_entropy_loss(logits, targets, {}, at::Reduction::None);
    if (cfg().train.positive_weight == 1.0) return per_sample.mean();
    auto weights = at::where(labels == 1, cfg().train.positive_weight, 1.0).to(at::kFloat);
    return (per_sample * weights).sum() / weights.sum();
  }

  void set_learning_rates() {
    const double mult = lr_multiplier(cfg().schedule.name, step_, total_steps_, cfg().schedule.warmup_ratio);
    auto& groups = optimizer_->param_groups();
    for (size_t i = 0; i < groups.size(); ++i) {
      static_cast<torch::optim::AdamWOptions&>(groups[i].options()).lr(base_lrs_[i] * mult);
    }
    current_lr_ = base_lrs_[0] * mult;
  }

  std::vector<Example> next_examples(int64_t n) {
    std::vector<Example> out;
    while (static_cast<int64_t>(out.size()) < n) {
      auto pair = stream_->next_pair();
      if (!pair) {
        stream_->start_epoch(++epoch_);
        continue;
      }
      out.push_back(example_from(*pair));
    }
    return out;
  }

  // n groups: each one demo's image with all its pairs (1 positive + negatives).
  std::vector<std::vector<Example>> next_groups(int64_t n) {
    std::vector<std::vector<Example>> out;
    while (static_cast<int64_t>(out.size()) < n) {
      auto group = stream_->next_group();
      if (!group) {
        stream_->start_epoch(++epoch_);
        continue;
      }
      auto& members = out.emplace_back();
      for (size_t k = 0; k < group->pairs.size(); ++k) members.push_back(example_from(*group, k));
    }
    return out;
  }

  void evaluate(std::ofstream& log) {
    session_.model->eval();
    if (session_.adapter) session_.adapter->set_training(false);
    const auto t0 = Clock::now();
    auto records = evaluate_shards(session_.model, *session_.builder, cfg().data.shards, cfg().eval.split,
                                   cfg().eval.batch_size, cfg().eval.max_items, {}, feature_cache_,
                                   cfg().eval.shared_prefix);
    if (session_.adapter) session_.adapter->set_training(true);
    if (records.empty()) {
      log_warn("eval: no \"{}\" pairs in {}; skipped", cfg().eval.split, cfg().data.shards);
      return;
    }
    const auto table = compute_metrics(records, DecisionRule::argmax());
    auto fmt_opt = [](const std::optional<double>& v) { return v ? fmt::format("{:.3f}", *v) : std::string("n/a"); };
    const auto& sc = table.overall.scores;
    log_info("eval {} @ step {}: precision {} recall {} f1 {} accuracy {} (n={}, {:.1f}s)", cfg().eval.split,
             step_, fmt_opt(sc.precision), fmt_opt(sc.recall), fmt_opt(sc.f1), fmt_opt(sc.accuracy),
             table.overall.counts.n(), std::chrono::duration<double>(Clock::now() - t0).count());
    auto opt_json = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); };
    log << nlohmann::json{{"step", step_}, {"eval_split", cfg().eval.split}, {"eval_precision", opt_json(sc.precision)},
                          {"eval_recall", opt_json(sc.recall)}, {"eval_f1", opt_json(sc.f1)},
                          {"eval_accuracy", opt_json(sc.accuracy)}, {"eval_n", table.overall.counts.n()}}.dump()
        << "\n";
    log.flush();
    const auto value = pick_metric(table, cfg().eval.metric);
    if (value && (!best_metric_ || *value > *best_metric_)) {
      best_metric_ = *value;
      if (session_.adapter) lora::save_adapter(run_dir_ + "/best", *session_.adapter, session_.model);
      // Base tensors trained in full (the random-init demo) belong to the best step too.
      if (cfg().trainable.vision_tower || cfg().trainable.language_model) {
        fs::create_directories(run_dir_ + "/best");
        write_trainable(run_dir_ + "/best/trainable.safetensors", false);
      }
      log_info("new best {} {:.4f} at step {} → {}/best", cfg().eval.metric, *value, step_, run_dir_);
    }
    session_.model->train();
  }

  void write_trainable(const std::string& path, bool with_rng) {
    std::vector<std::pair<std::string, at::Tensor>> tensors;
    for (auto& [name, t] : session_.trainable) tensors.emplace_back(name, t.detach());
    if (with_rng) tensors.emplace_back("rng.cpu", at::detail::getDefaultCPUGenerator().get_state());
    model::write_safetensors(path, tensors, {{"producer", "motif train"}});
  }

  void save_checkpoint() {
    const auto root = run_dir_ + "/checkpoints";
    fs::create_directories(root);
    write_directory_atomically(fmt::format("{}/step-{:07}", root, step_), [&](const std::string& tmp) {
      write_trainable(tmp + "/trainable.safetensors", true);
      torch::serialize::OutputArchive archive;
      optimizer_->save(archive);
      archive.save_to(tmp + "/optimizer.pt");
      nlohmann::json state{{"step", step_}, {"epoch", epoch_}, {"total_steps", total_steps_},
                           {"stream", nlohmann::json::parse(stream_->state().to_json())},
                           {"best_metric", best_metric_ ? nlohmann::json(*best_metric_) : nlohmann::json()}};
      write_text_atomically(tmp + "/state.json", state.dump(2) + "\n");
    });
    auto all = checkpoints();  // keep-last-N
    for (size_t i = 0; i + static_cast<size_t>(cfg().checkpoint.keep_last) < all.size(); ++i) fs::remove_all(all[i]);
  }

  // Complete checkpoint folders (step-NNNNNNN with a state.json), oldest first.
  std::vector<std::string> checkpoints() const {
    const auto root = run_dir_ + "/checkpoints";
    std::vector<std::string> out;
    if (!fs::exists(root)) return out;
    for (const auto& e : fs::directory_iterator(root)) {
      const auto name = e.path().filename().string();
      if (name.rfind("step-", 0) != 0 || name.find(".tmp") != std::string::npos) continue;
      if (fs::exists(e.path() / "state.json")) out.push_back(e.path().string());
    }
    std::sort(out.begin(), out.end());
    return out;
  }

  std::string latest_checkpoint() const {
    const auto all = checkpoints();
    return all.empty() ? "" : all.back();
  }

  Session session_;
  std::string run_dir_;
  std::vector<at::Tensor> trainable_tensors_;  // session_.trainable's tensors, for clipping
  std::unique_ptr<torch::optim::AdamW> optimizer_;
  std::vector<double> base_lrs_;
  std::unique_ptr<data::PairStream> stream_;
  data::FeatureCachePolicy feature_cache_;  // cached vision features in place of the frozen tower
  int64_t step_ = 0, steps_per_epoch_ = 1, total_steps_ = 1;
  int64_t samples_ = 0;  // prompts trained on in this process (for samples/s)
  int epoch_ = 0;
  double current_lr_ = 0.0;
  std::optional<double> best_metric_;
};

}  // namespace

TrainResult run_training(const TrainConfig& config) {
  if (config.data.shards.empty()) {
    throw ConfigError(fmt::format("{}: data.shards: folder of shards (motif build-shards) is required for "
                                  "training", config.source_file));
  }
  const auto& dir = config.output_dir;
  if (fs::exists(dir + "/checkpoints") || fs::exists(dir + "/adapter")) {
    throw ConfigError(fmt::format("{}: already holds a run; use --resume {} or another --out", dir, dir));
  }
  fs::create_directories(dir);
  write_text_atomically(dir + "/config.yaml", to_yaml(config));
  Trainer trainer(config, dir);
  return trainer.run();
}

TrainResult resume_training(const std::string& resume_dir) {
  auto config = load_train_config(resume_dir + "/config.yaml");
  Trainer trainer(config, resume_dir);
  trainer.restore_latest();
  return trainer.run();
}

}  // namespace motif::train
