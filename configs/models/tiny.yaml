# The hf-tiny fixture model (tests/fixtures/hf-tiny/config.json), as a preset.
# Vocab 576 = 512 SentencePiece pieces + <image>=512 + <pad>=513, padded to a multiple of 64.
name: tiny
image_token_index: 512
pad_token_id: 513
vision_feature_layer: -2
vision_feature_select_strategy: default
vision: {hidden_size: 32, num_hidden_layers: 2, num_attention_heads: 4, intermediate_size: 128,
         image_size: 28, patch_size: 14}
text: {hidden_size: 64, num_hidden_layers: 2, num_attention_heads: 4, num_key_value_heads: 4,
       intermediate_size: 128, vocab_size: 576, rms_norm_eps: 1.0e-5}
