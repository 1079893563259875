// Negatives per demo: the N least similar distinct motion descriptions of the pool (by
// text_similarity.h), excluding the demo's own description; ties broken by the description string
// (byte order, ascending). The similarity of each chosen negative is kept for the shards.
//
// Usage:
//   NegativePool pool(all_descriptions);            // deduplicated and sorted inside
//   auto negs = pool.choose("shake up and down 3 times", 10);
#pragma once

#include <string>
#include <vector>

#include "data/text_similarity.h"

namespace motif::data {

struct Negative {
  std::string motion;
  float similarity = 0.f;
};

class NegativePool {
 public:
  // TF-IDF over the distinct descriptions.
  explicit NegativePool(const std::vector<std::string>& descriptions);
  // Given embeddings (rows aligned with `descriptions` after dedup+sort, see descriptions()).
  NegativePool(const std::vector<std::string>& descriptions, TextEmbeddings embeddings);

  const std::vector<std::string>& descriptions() const { return descriptions_; }

  // Similarity between two pool members; Error when one is not in the pool.
  float similarity(const std::string& a, const std::string& b) const;

  // Up to n negatives for `positive` (which must be in the pool), least similar first.
  std::vector<Negative> choose(const std::string& positive, int n) const;

 private:
  size_t index_of(const std::string& d) const;
  std::vector<std::string> descriptions_;
  TextEmbeddings embeddings_;
};

}  // namespace motif::data
