# host3r_tiny_r256.yaml with 8 decoder blocks per view instead of 4 (recipe-study variant,
# train/README.md "Recipe study"): the start is the shipped model grown by
# `host3r convert --grow-decoder 8 assets/models/host3r-tiny.safetensors OUT.safetensors`, which
# computes the same function (the new blocks start as the identity) and carries this config.
patch_size: 16
enc_dim: 128
enc_depth: 6
enc_heads: 2
dec_dim: 128
dec_depth: 8
dec_heads: 2
mlp_ratio: 4
rope_base: 100
head: dpt
dpt_layer_dims: [32, 64, 128, 128]
dpt_feature_dim: 64
dpt_last_dim: 32
resize: long_side
image_size: 256
