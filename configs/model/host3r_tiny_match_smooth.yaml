# configs/model/host3r_tiny_match.yaml with one descriptor per token, bilinearly upsampled to
# the pixels (desc_subgrid 1) instead of MASt3R's 16 x 16 pixel-shuffled ones: the MLP no longer
# learns 256 separate per-pixel maps. On two scenes (overfit probe, head only, 300 steps) the
# InfoNCE fell to 9.2 against 11.4 for the pixel-shuffled head (chance 12.5); +140,322
# parameters (fc2 256 -> 17 per token; the pixel-shuffled head adds 2,368,512).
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
desc_dim: 16
desc_conf: true
desc_mlp_ratio: 1
desc_subgrid: 1
resize: long_side
image_size: 128
