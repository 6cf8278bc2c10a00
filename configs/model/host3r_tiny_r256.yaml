# host3r-tiny at twice the input resolution (recipe-study variant, train/README.md "Recipe
# study"): the same weights and layout as configs/model/host3r_tiny.yaml, run at 256x192 /
# 192x256 (16x12 = 192 patch tokens instead of 8x6 = 48), so each token covers an 8x8 region
# of a 128x96 crop. `host3r infer` resizes the long side to image_size.
patch_size: 16
enc_dim: 128
enc_depth: 6
enc_heads: 2
dec_dim: 128
dec_depth: 4
dec_heads: 2
mlp_ratio: 4
rope_base: 100
head: dpt
dpt_layer_dims: [32, 64, 128, 128]
dpt_feature_dim: 64
dpt_last_dim: 32
resize: long_side
image_size: 256
