# Architecture of the `medium-336` benchmark (configs/bench/medium-336.yaml): vision hidden 256,
# 4 layers, 4 heads, MLP 1024, image 336, patch 14 (576 image tokens); text hidden 512, 4 layers, 8 heads,
# MLP 1376; vocabulary 576 (the fixture tokenizer's 512 pieces + <image>=512 + <pad>=513, padded).
name: bench-medium-336
image_token_index: 512
pad_token_id: 513
vision: {hidden_size: 256, num_hidden_layers: 4, num_attention_heads: 4, intermediate_size: 1024,
         image_size: 336, patch_size: 14}
text: {hidden_size: 512, num_hidden_layers: 4, num_attention_heads: 8, intermediate_size: 1376,
       vocab_size: 576, rms_norm_eps: 1.0e-5}
