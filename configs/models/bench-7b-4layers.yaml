# LLaVA-1.5-7B at its real widths with 4 of its 32 decoder layers (configs/bench/7b-4layers.yaml):
# the full CLIP ViT-L/14-336 tower, the mlp2x_gelu projector, and Vicuna-7B's layer shape (hidden
# 4096, 32 heads, MLP 11008, vocab 32000). A 32-layer step costs the vision tower plus 8× the
# decoder part of this one; random weights, so no checkpoint is needed.
name: bench-7b-4layers
image_token_index: -200
pad_token_id: 0
vision_feature_layer: -2
vision_feature_select_strategy: default
vision: {hidden_size: 1024, num_hidden_layers: 24, num_attention_heads: 16, intermediate_size: 4096,
         image_size: 336, patch_size: 14, layer_norm_eps: 1.0e-5}
text: {hidden_size: 4096, num_hidden_layers: 4, num_attention_heads: 32, num_key_value_heads: 32,
       intermediate_size: 11008, vocab_size: 32000, rms_norm_eps: 1.0e-5, rope_theta: 10000.0,
       max_position_embeddings: 4096}
