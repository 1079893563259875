#include "eval/ranking.h"

#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include <algorithm>

#include "eval/report.h"

namespace motif::eval {
namespace {

// Competition ranks of `key` over `order`, sorted so that `key` does not increase.
template <typename Key>
void assign_ranks(std::vector<RankedCandidate>& order, Key key, int64_t RankedCandidate::*field) {
  for (size_t i = 0; i < order.size(); ++i) {
    order[i].*field = (i > 0 && key(order[i]) == key(order[i - 1])) ? order[i - 1].*field : static_cast<int64_t>(i) + 1;
  }
}

}  // namespace

std::vector<RankedCandidate> rank_candidates(std::vector<RankedCandidate> order, int64_t top) {
  std::sort(order.begin(), order.end(), [](const RankedCandidate& a, const RankedCandidate& b) {
    return a.logit_diff != b.logit_diff ? a.logit_diff > b.logit_diff : a.name < b.name;
  });
  assign_ranks(order, [](const RankedCandidate& r) { return r.logit_diff; }, &RankedCandidate::rank_logit);
  // P(1) is monotone in the logit difference, so the same order sorts P(1) (ties where it saturates).
  std::stable_sort(order.begin(), order.end(),
                   [](const RankedCandidate& a, const RankedCandidate& b) { return a.p1 > b.p1; });
  assign_ranks(order, [](const RankedCandidate& r) { return r.p1; }, &RankedCandidate::rank_p1);
  if (top > 0 && static_cast<int64_t>(order.size()) > top) order.resize(static_cast<size_t>(top));
  return order;
}

std::string ranking_markdown(const std::vector<RankedCandidate>& ranked) {
  std::string out = "| rank | demo | P(1) | logit diff | rank by logit diff |\n|---:|---|---:|---:|---:|\n";
  for (const auto& r : ranked) {
    out += fmt::format("| {} | {} | {:.4f} | {:+.3f} | {} |\n", r.rank_p1, markdown_cell(r.name), r.p1, r.logit_diff,
                       r.rank_logit);
  }
  return out;
}

std::string ranking_csv(const std::vector<RankedCandidate>& ranked) {
  std::string out = "rank,demo,p1,logit_diff,rank_logit_diff,kind,path\n";
  for (const auto& r : ranked) {
    out += fmt::format("{},{},{:.17g},{:.17g},{},{},{}\n", r.rank_p1, csv_field(r.name), r.p1, r.logit_diff, r.rank_logit,
                       r.is_demo ? "demo" : "image", csv_field(r.path));
  }
  return out;
}

std::string candidates_to_json(const std::vector<RankedCandidate>& candidates) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& c : candidates) rows.push_back({c.name, c.path, c.is_demo, c.p1, c.logit_diff});
  return rows.dump();
}

std::vector<RankedCandidate> candidates_from_json(const std::string& text) {
  std::vector<RankedCandidate> out;
  for (const auto& row : nlohmann::json::parse(text)) {
    RankedCandidate c;
    c.name = row.at(0).get<std::string>();
    c.path = row.at(1).get<std::string>();
    c.is_demo = row.at(2).get<bool>();
    c.p1 = row.at(3).get<double>();
    c.logit_diff = row.at(4).get<double>();
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace motif::eval
