// Embedders backed by a LLaVA checkpoint, for `motif build-shards --embed-model`:
//   frames: the frozen CLIP tower's selected features (layer −2, CLS dropped), mean-pooled over
//           patches and L2-normalised — the paper embeds with ResNet18; CLIP is the tower we have;
//   texts:  the LLM's input embeddings of the description's tokens (no BOS), mean-pooled and
//           L2-normalised, compared by cosine.
// Torch stays out of this header so the torch-free data tools can call it.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "data/frame_embedding.h"
#include "data/text_similarity.h"

namespace motif::data {

struct ModelEmbedders {
  FrameEmbedder frames;
  std::function<TextEmbeddings(const std::vector<std::string>&)> texts;
};

// model: weights (file or folder); config: empty = beside the weights; tokenizer: its
// tokenizer.model (needed for texts).
ModelEmbedders load_model_embedders(const std::string& model, const std::string& config,
                                    const std::string& tokenizer);

}  // namespace motif::data
