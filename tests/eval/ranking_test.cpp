// Tests eval/ranking.cpp: the order (P(1), then logit difference, then name), competition ranks
// on both keys, --top, and the Markdown / CSV tables' rows.
#include "eval/ranking.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sstream>

namespace motif::eval {
namespace {

RankedCandidate candidate(const std::string& name, double p1, double logit_diff, bool is_demo = true) {
  RankedCandidate c;
  c.name = name;
  c.path = "demos/" + name;
  c.is_demo = is_demo;
  c.p1 = p1;
  c.logit_diff = logit_diff;
  return c;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// Two confident positives saturate P(1) at 1 (equal rank 1) while their logit differences keep
// them apart; a tie on both keys shares both ranks; the next rank skips ("1224").
std::vector<RankedCandidate> scored() {
  return {candidate("d", 0.25, -1.1), candidate("a", 1.0, 30.0), candidate("c", 0.5, 0.0), candidate("b", 1.0, 40.0),
          candidate("e", 0.5, 0.0, false)};
}

TEST(Ranking, SortsByP1ThenLogitDifferenceThenNameWithCompetitionRanks) {
  const auto ranked = rank_candidates(scored());
  ASSERT_EQ(ranked.size(), 5u);
  std::vector<std::string> names;
  for (const auto& r : ranked) names.push_back(r.name);
  EXPECT_THAT(names, ::testing::ElementsAre("b", "a", "c", "e", "d"));
  EXPECT_EQ(ranked[0].rank_p1, 1);
  EXPECT_EQ(ranked[1].rank_p1, 1);  // P(1) saturated: a tie
  EXPECT_EQ(ranked[2].rank_p1, 3);
  EXPECT_EQ(ranked[3].rank_p1, 3);
  EXPECT_EQ(ranked[4].rank_p1, 5);
  EXPECT_EQ(ranked[0].rank_logit, 1);
  EXPECT_EQ(ranked[1].rank_logit, 2);  // the logit difference still orders them
  EXPECT_EQ(ranked[2].rank_logit, 3);
  EXPECT_EQ(ranked[3].rank_logit, 3);
  EXPECT_EQ(ranked[4].rank_logit, 5);
}

TEST(Ranking, TopKeepsTheBestAndRanksCountAllCandidates) {
  const auto top2 = rank_candidates(scored(), 2);
  ASSERT_EQ(top2.size(), 2u);
  EXPECT_EQ(top2[0].name, "b");
  EXPECT_EQ(top2[1].name, "a");
  EXPECT_EQ(rank_candidates(scored(), 0).size(), 5u);
  EXPECT_EQ(rank_candidates(scored(), 9).size(), 5u);
  EXPECT_TRUE(rank_candidates({}).empty());
}

TEST(Ranking, TablesHaveOneRowPerCandidateInRankOrder) {
  auto input = scored();
  input[0].name = "d|e,\"f\"";  // Markdown's and CSV's special characters
  const auto ranked = rank_candidates(input);
  const auto md = lines_of(ranking_markdown(ranked));
  ASSERT_EQ(md.size(), 7u);
  EXPECT_EQ(md[0], "| rank | demo | P(1) | logit diff | rank by logit diff |");
  EXPECT_EQ(md[2], "| 1 | b | 1.0000 | +40.000 | 1 |");
  EXPECT_EQ(md[6], "| 5 | d\\|e,\"f\" | 0.2500 | -1.100 | 5 |");
  const auto csv = lines_of(ranking_csv(ranked));
  ASSERT_EQ(csv.size(), 6u);
  EXPECT_EQ(csv[0], "rank,demo,p1,logit_diff,rank_logit_diff,kind,path");
  EXPECT_EQ(csv[1], "1,b,1,40,1,demo,demos/b");
  EXPECT_EQ(csv[4], "3,e,0.5,0,3,image,demos/e");
  EXPECT_EQ(csv[5], "5,\"d|e,\"\"f\"\"\",0.25,-1.1000000000000001,5,demo,demos/d");
}

}  // namespace
}  // namespace motif::eval
