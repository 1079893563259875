// Ranking scored candidates against one motion description (`motif rank`): best first by P(1)
// and, because P(1) saturates at 1 for confident positives, also by logit("1") - logit("0"),
// which keeps ordering them (the MotIF appendix ranks by both). Torch-free.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace motif::eval {

struct RankedCandidate {
  std::string name, path;
  bool is_demo = false;     // a demo folder (else an image file)
  double p1 = 0.0;          // P(1)
  double logit_diff = 0.0;  // logit("1") - logit("0")
  int64_t rank_p1 = 0;      // competition ranks ("1224"), set by rank_candidates
  int64_t rank_logit = 0;
};

// Sorts by P(1), highest first (equal P(1) by logit difference, then by name), sets both ranks
// and keeps the first `top` (0: all).
std::vector<RankedCandidate> rank_candidates(std::vector<RankedCandidate> candidates, int64_t top = 0);

// | rank | demo | P(1) | logit diff | rank by logit diff |
std::string ranking_markdown(const std::vector<RankedCandidate>& ranked);

// rank,demo,p1,logit_diff,rank_logit_diff,kind,path (full precision; kind is demo or image)
std::string ranking_csv(const std::vector<RankedCandidate>& ranked);

// Scored candidates as JSON text and back, doubles exact (data-parallel `rank` gathers them).
std::string candidates_to_json(const std::vector<RankedCandidate>& candidates);
std::vector<RankedCandidate> candidates_from_json(const std::string& text);

}  // namespace motif::eval
