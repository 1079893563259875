# The embedded demo's model: small enough to train in minutes on 2 cores, large enough to see the
# trajectory (56 px images → 16 image tokens). Vocabulary of the fixture's tiny tokenizer:
# 512 pieces + <image>=512 + <pad>=513, padded to 576.
name: demo
image_token_index: 512
pad_token_id: 513
vision: {hidden_size: 64, num_hidden_layers: 3, num_attention_heads: 4, intermediate_size: 256,
         image_size: 56, patch_size: 14}
text: {hidden_size: 128, num_hidden_layers: 2, num_attention_heads: 4, intermediate_size: 256,
       vocab_size: 576, rms_norm_eps: 1.0e-5}
