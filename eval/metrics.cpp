#include "eval/metrics.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "common/error.h"

namespace motif::eval {
namespace {

std::optional<double> ratio(int64_t num, int64_t den) {
  if (den == 0) return std::nullopt;
  return static_cast<double>(num) / static_cast<double>(den);
}

void validate_record(const EvalRecord& r, size_t index) {
  const auto where = [&] {
    return fmt::format("eval record {} (category '{}', split '{}', agent '{}')", index, r.category,
                       r.split, r.agent);
  };
  if (r.category.empty()) throw Error(fmt::format("{}: empty task category", where()));
  if (r.label != 0 && r.label != 1) {
    throw Error(fmt::format("{}: label must be 0 or 1, got {}", where(), r.label));
  }
  if (!std::isfinite(r.p1) || r.p1 < 0.0 || r.p1 > 1.0) {
    throw Error(fmt::format("{}: p1 must be a probability in [0, 1], got {}", where(), r.p1));
  }
}

// Mean of the defined values; adds how many there were to *count.
std::optional<double> mean_defined(const std::vector<std::optional<double>>& values, int* count) {
  double sum = 0.0;
  int n = 0;
  for (const auto& v : values) {
    if (!v) continue;
    sum += *v;
    ++n;
  }
  *count = n;
  if (n == 0) return std::nullopt;
  return sum / n;
}

MacroScores macro_of(const std::vector<CategoryMetrics>& per_task) {
  std::vector<std::optional<double>> p, r, f, a;
  for (const auto& c : per_task) {
    p.push_back(c.scores.precision);
    r.push_back(c.scores.recall);
    f.push_back(c.scores.f1);
    a.push_back(c.scores.accuracy);
  }
  MacroScores m;
  m.mean.precision = mean_defined(p, &m.precision_categories);
  m.mean.recall = mean_defined(r, &m.recall_categories);
  m.mean.f1 = mean_defined(f, &m.f1_categories);
  m.mean.accuracy = mean_defined(a, &m.accuracy_categories);
  m.total_categories = static_cast<int>(per_task.size());
  return m;
}

}  // namespace

double p1_from_logits(double logit_0, double logit_1) {
  MOTIF_CHECK(std::isfinite(logit_0) && std::isfinite(logit_1),
              "P(1) needs finite logits, got logit_0 = {}, logit_1 = {}", logit_0, logit_1);
  // softmax([l0, l1])[1] = 1 / (1 + exp(l0 - l1)). Exponentiate only a non-positive number so
  // nothing overflows: for d = l1 - l0 >= 0 use 1 / (1 + e^-d), else e^d / (1 + e^d).
  const double d = logit_1 - logit_0;
  if (d >= 0.0) return 1.0 / (1.0 + std::exp(-d));
  const double e = std::exp(d);
  return e / (1.0 + e);
}

DecisionRule DecisionRule::argmax() { return DecisionRule(/*is_argmax=*/true, 0.5); }

DecisionRule DecisionRule::threshold(double t) {
  MOTIF_CHECK(std::isfinite(t) && t >= 0.0 && t <= 1.0,
              "decision threshold must be in [0, 1], got {}", t);
  return DecisionRule(/*is_argmax=*/false, t);
}

int DecisionRule::decide(double p1) const {
  if (argmax_) return p1 > 0.5 ? 1 : 0;  // tie -> 0
  return p1 >= value_ ? 1 : 0;
}

std::string DecisionRule::describe() const {
  if (argmax_) return "argmax (p1 > 0.5, tie -> 0)";
  return fmt::format("p1 >= {}", value_);
}

void Confusion::add(int label, int predicted) {
  if (label == 1) {
    (predicted == 1 ? tp : fn) += 1;
  } else {
    (predicted == 1 ? fp : tn) += 1;
  }
}

Confusion& Confusion::operator+=(const Confusion& other) {
  tp += other.tp;
  fp += other.fp;
  tn += other.tn;
  fn += other.fn;
  return *this;
}

Scores scores_of(const Confusion& c) {
  Scores s;
  s.precision = ratio(c.tp, c.tp + c.fp);
  s.recall = ratio(c.tp, c.tp + c.fn);
  if (s.precision && s.recall) s.f1 = ratio(2 * c.tp, 2 * c.tp + c.fp + c.fn);
  s.accuracy = ratio(c.tp + c.tn, c.n());
  return s;
}

MetricsTable compute_metrics(const std::vector<EvalRecord>& records,
                             const DecisionRule& rule,
                             const std::vector<std::string>& categories) {
  std::map<std::string, Confusion> counts;
  for (size_t i = 0; i < records.size(); ++i) {
    const EvalRecord& r = records[i];
    validate_record(r, i);
    counts[r.category].add(r.label, rule.decide(r.p1));
  }

  std::vector<std::string> order;
  for (const auto& c : categories) {
    MOTIF_CHECK(!c.empty(), "category list entry {} is empty", order.size());
    MOTIF_CHECK(std::find(order.begin(), order.end(), c) == order.end(),
                "category '{}' listed twice", c);
    order.push_back(c);
  }
  for (const auto& [name, unused] : counts) {  // std::map: sorted by name
    if (std::find(order.begin(), order.end(), name) == order.end()) order.push_back(name);
  }

  MetricsTable table;
  table.rule = rule.describe();
  table.overall.category = "overall";
  for (const auto& name : order) {
    CategoryMetrics m;
    m.category = name;
    const auto it = counts.find(name);
    if (it != counts.end()) m.counts = it->second;
    m.scores = scores_of(m.counts);
    table.overall.counts += m.counts;
    table.per_task.push_back(m);
  }
  table.overall.scores = scores_of(table.overall.counts);
  table.macro = macro_of(table.per_task);
  return table;
}

std::vector<EvalRecord> filter_records(const std::vector<EvalRecord>& records,
                                       const std::string& split,
                                       const std::string& agent) {
  std::vector<EvalRecord> out;
  for (const auto& r : records) {
    if ((split.empty() || r.split == split) && (agent.empty() || r.agent == agent)) {
      out.push_back(r);
    }
  }
  return out;
}

std::vector<PrPoint> precision_recall_curve(const std::vector<EvalRecord>& records) {
  // Walk thresholds from the highest p1 down, accumulating the records at each distinct p1.
  std::vector<std::pair<double, int>> scored;  // (p1, label)
  int64_t positives = 0;
  for (size_t i = 0; i < records.size(); ++i) {
    validate_record(records[i], i);
    scored.emplace_back(records[i].p1, records[i].label);
    positives += records[i].label;
  }
  if (positives == 0) return {};
  std::sort(scored.begin(), scored.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });

  std::vector<PrPoint> curve;
  int64_t tp = 0;
  int64_t fp = 0;
  for (size_t i = 0; i < scored.size();) {
    const double t = scored[i].first;
    for (; i < scored.size() && scored[i].first == t; ++i) (scored[i].second == 1 ? tp : fp) += 1;
    PrPoint p;
    p.threshold = t;
    p.tp = tp;
    p.fp = fp;
    p.fn = positives - tp;
    p.precision = static_cast<double>(tp) / static_cast<double>(tp + fp);
    p.recall = static_cast<double>(tp) / static_cast<double>(positives);
    curve.push_back(p);
  }
  std::reverse(curve.begin(), curve.end());  // ascending threshold
  return curve;
}

std::optional<double> average_precision(const std::vector<PrPoint>& curve) {
  if (curve.empty()) return std::nullopt;
  for (size_t i = 1; i < curve.size(); ++i) {
    MOTIF_CHECK(curve[i - 1].threshold < curve[i].threshold,
                "average precision: curve point {} (threshold {}) is not above point {} ({}); "
                "pass precision_recall_curve() output",
                i, curve[i].threshold, i - 1, curve[i - 1].threshold);
  }
  double ap = 0.0;
  double previous_recall = 0.0;
  for (auto it = curve.rbegin(); it != curve.rend(); ++it) {  // decreasing threshold
    ap += (it->recall - previous_recall) * it->precision;
    previous_recall = it->recall;
  }
  return ap;
}

}  // namespace motif::eval
