#include "data/text_similarity.h"

#include <cmath>
#include <map>
#include <set>

namespace motif::data {

std::vector<std::string> tokenize(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (std::isalnum(c) && c < 128) {
      cur.push_back(static_cast<char>(std::tolower(c)));
    } else if (!cur.empty()) {
      out.push_back(cur);
      cur.clear();
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

TextEmbeddings tfidf_embeddings(const std::vector<std::string>& docs) {
  std::vector<std::map<std::string, int>> tf(docs.size());
  std::map<std::string, int> df;
  for (size_t i = 0; i < docs.size(); ++i) {
    for (const auto& t : tokenize(docs[i])) ++tf[i][t];
    for (const auto& [t, n] : tf[i]) ++df[t];
  }
  std::map<std::string, size_t> column;
  for (const auto& [t, n] : df) column.emplace(t, column.size());
  const double d = static_cast<double>(docs.size());
  TextEmbeddings out(docs.size(), std::vector<float>(column.size(), 0.f));
  for (size_t i = 0; i < docs.size(); ++i) {
    double norm2 = 0;
    std::vector<double> row(column.size(), 0.0);
    for (const auto& [t, n] : tf[i]) {
      const double idf = std::log((1.0 + d) / (1.0 + df[t])) + 1.0;
      row[column[t]] = n * idf;
      norm2 += row[column[t]] * row[column[t]];
    }
    const double inv = norm2 > 0 ? 1.0 / std::sqrt(norm2) : 0.0;
    for (size_t c = 0; c < row.size(); ++c) out[i][c] = static_cast<float>(row[c] * inv);
  }
  return out;
}

float dot(const std::vector<float>& a, const std::vector<float>& b) {
  double s = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) s += static_cast<double>(a[i]) * b[i];
  return static_cast<float>(s);
}

}  // namespace motif::data
