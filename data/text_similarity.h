// Text similarity between motion descriptions, used to pick negatives.
//
// TF-IDF cosine (the default), exactly:
//   tokens   maximal runs of ASCII letters/digits after ASCII lower-casing ("3" is a token);
//   corpus   the D distinct descriptions of the pool;
//   tf       raw count of the token in the description;
//   idf      ln((1 + D) / (1 + df)) + 1, df = number of pool descriptions containing the token
//            (scikit-learn's smooth_idf);
//   vector   tf * idf over the pool vocabulary (sorted), L2-normalised; similarity = dot product.
// Mean-pooled LLM token embeddings can replace it: any L2-normalised dense rows work.
#pragma once

#include <string>
#include <vector>

namespace motif::data {

// Row i embeds docs[i]; rows are L2-normalised (an empty document gives a zero row).
using TextEmbeddings = std::vector<std::vector<float>>;

std::vector<std::string> tokenize(const std::string& text);

TextEmbeddings tfidf_embeddings(const std::vector<std::string>& docs);

float dot(const std::vector<float>& a, const std::vector<float>& b);

}  // namespace motif::data
