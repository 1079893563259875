// train::frozen_weights_to_heap on a mapped checkpoint: the decoder's frozen weights become heap
// copies (q,k,v and gate,up packed, o_proj and down_proj copied), the values kept; under
// MOTIF_HEAP_WEIGHTS=0 they stay the checkpoint's views, and the account says which.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdlib>

#include "common/mapped_pages.h"
#include "kernels/blas_gemm.h"
#include "model/llama.h"
#include "tests/support/tiny_session.h"

namespace motif::train {
namespace {

// Unsets the variable when the test ends, whatever it was set to.
struct ScopedEnv {
  ScopedEnv(const char* name, const char* value) : name_(name) { setenv(name, value, 1); }
  ~ScopedEnv() { unsetenv(name_); }
  const char* name_;
};

TEST(FrozenWeightsToHeap, CopiesTheMappedDecoderWeightsUnlessTurnedOff) {
  if (!onednn_sgemm_loaded()) GTEST_SKIP() << "the copies are made for weights whose products run on oneDNN";
  const auto ckpt = test::temp_dir("frozen_weights") + "/ckpt";
  ASSERT_EQ(test::run_command(test::motif_binary() + " init --config tiny --dtype f32 --out " + ckpt + " --seed 3"), 0);
  for (const bool turned_off : {true, false}) {
    SCOPED_TRACE(turned_off ? "MOTIF_HEAP_WEIGHTS=0" : "default");
    std::unique_ptr<ScopedEnv> env;
    if (turned_off) env = std::make_unique<ScopedEnv>("MOTIF_HEAP_WEIGHTS", "0");
    auto s = test::tiny_session({"model.weights=" + ckpt});
    auto& layer = *s.model->language_model->model->layers[0]->as<model::LlamaDecoderLayerImpl>();
    const std::vector<const at::Tensor*> weights{&layer.self_attn->q_proj->weight, &layer.self_attn->o_proj->weight,
                                                 &layer.mlp->up_proj->weight, &layer.mlp->down_proj->weight};
    std::vector<at::Tensor> values;
    for (const auto* w : weights) {
      ASSERT_TRUE(in_file_mapping(w->data_ptr(), w->nbytes())) << "loaded as views of the checkpoint";
      values.push_back(w->clone());
    }
    const auto account = frozen_weights_to_heap(s);
    EXPECT_EQ(account, turned_off ? "left as loaded (MOTIF_HEAP_WEIGHTS=0)" : "copied to the heap");
    for (size_t i = 0; i < weights.size(); ++i) {
      EXPECT_EQ(in_file_mapping(weights[i]->data_ptr(), weights[i]->nbytes()), turned_off) << i;
      EXPECT_TRUE(at::equal(*weights[i], values[i])) << i << ": values kept";
    }
  }
}

}  // namespace
}  // namespace motif::train
