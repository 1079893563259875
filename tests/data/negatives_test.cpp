// Negatives: TF-IDF formula and the chosen set against a brute-force ranking.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "common/error.h"
#include "data/negatives.h"

namespace motif::data {
namespace {

TEST(TextSimilarity, Tokenize) {
  EXPECT_EQ(tokenize("Shake it, up & down 3 TIMES!"),
            (std::vector<std::string>{"shake", "it", "up", "down", "3", "times"}));
  EXPECT_TRUE(tokenize("  ,, ").empty());
}

// Brute force written independently: cosine of raw tf * smooth idf maps.
double brute_cosine(const std::vector<std::string>& pool, const std::string& a, const std::string& b) {
  std::map<std::string, int> df;
  for (const auto& d : pool) {
    const auto t = tokenize(d);
    for (const auto& w : std::set<std::string>(t.begin(), t.end())) ++df[w];
  }
  auto vec = [&](const std::string& d) {
    std::map<std::string, double> v;
    for (const auto& w : tokenize(d)) v[w] += 1.0;
    for (auto& [w, x] : v) x *= std::log((1.0 + static_cast<double>(pool.size())) / (1.0 + df[w])) + 1.0;
    return v;
  };
  const auto va = vec(a), vb = vec(b);
  double dotp = 0, na = 0, nb = 0;
  for (const auto& [w, x] : va) {
    na += x * x;
    if (vb.count(w)) dotp += x * vb.at(w);
  }
  for (const auto& [w, x] : vb) nb += x * x;
  return dotp / std::sqrt(na * nb);
}

TEST(Negatives, EqualBruteForceRanking) {
  const std::vector<std::string> pool = {
      "shake up and down 3 times", "shake left and right 2 times", "stir clockwise 2 times",
      "stir counterclockwise 3 times", "go straight forward", "move it straight to the left",
      "draw a circle clockwise", "draw a circle counterclockwise", "wipe left and right 3 times",
      "take a detour to the left of the chair", "take a detour to the right of the chair",
      "shake up and down 3 times",  // duplicate: the pool is distinct descriptions
      "brush downward 3 times", "spread in circles counterclockwise 2 times"};
  const NegativePool p(pool);
  const std::set<std::string> distinct(pool.begin(), pool.end());
  ASSERT_EQ(p.descriptions().size(), distinct.size());
  const std::vector<std::string> uniq(distinct.begin(), distinct.end());
  for (const auto& pos : uniq) {
    std::vector<std::pair<double, std::string>> all;
    for (const auto& d : uniq) {
      if (d != pos) all.emplace_back(brute_cosine(uniq, pos, d), d);
    }
    std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) {
      if (std::abs(a.first - b.first) > 1e-9) return a.first < b.first;
      return a.second < b.second;
    });
    const auto got = p.choose(pos, 5);
    ASSERT_EQ(got.size(), 5u);
    for (size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].motion, all[i].second) << "positive \"" << pos << "\" rank " << i;
      EXPECT_NEAR(got[i].similarity, all[i].first, 1e-5);
      EXPECT_NE(got[i].motion, pos);
    }
    EXPECT_NEAR(p.similarity(pos, pos), 1.0, 1e-5);
  }
  // Asking for more than the pool gives all other descriptions.
  EXPECT_EQ(p.choose("go straight forward", 100).size(), uniq.size() - 1);
  EXPECT_THROW(p.choose("not in the pool", 3), Error);
}

TEST(Negatives, TiesBrokenByString) {
  // No shared tokens: all similarities are 0, so the order is the string order.
  const NegativePool p({"alpha", "delta", "charlie", "bravo", "echo"});
  const auto got = p.choose("charlie", 3);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].motion, "alpha");
  EXPECT_EQ(got[1].motion, "bravo");
  EXPECT_EQ(got[2].motion, "delta");
}

}  // namespace
}  // namespace motif::data
