# LLaVA-1.5-7B: CLIP ViT-L/14-336 + mlp2x_gelu projector + Vicuna-7B v1.5 (spec §1–3).
# Original LLaVA (liuhaotian/llava-v1.5-7b) vocabulary: 32000; the image is -200 in input ids.
# For llava-hf/llava-1.5-7b-hf use vocab_size 32064, image_token_index 32000, pad_token_id 32001.
name: llava-1.5-7b
image_token_index: -200
pad_token_id: 0
vision_feature_layer: -2
vision_feature_select_strategy: default
vision: {hidden_size: 1024, num_hidden_layers: 24, num_attention_heads: 16, intermediate_size: 4096,
         image_size: 336, patch_size: 14, layer_norm_eps: 1.0e-5}
text: {hidden_size: 4096, num_hidden_layers: 32, num_attention_heads: 32, num_key_value_heads: 32,
       intermediate_size: 11008, vocab_size: 32000, rms_norm_eps: 1.0e-5, rope_theta: 10000.0,
       max_position_embeddings: 4096}
