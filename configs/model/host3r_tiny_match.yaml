# host3r-tiny with a matching head (MASt3R "catmlp+dpt", shared/spec/matching-head.md): the
# host3r_tiny trunk and DPT heads unchanged, plus per view an MLP on the concatenated encoder
# and last-decoder tokens (256 -> 256 -> 17 x 16 x 16) giving a unit 16-D descriptor and a
# confidence per pixel. Smaller than MASt3R's head (24-D, hidden 4 x (E + D)) so that it stays
# a small share of the tiny model's cost: +2,368,512 parameters.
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
resize: long_side
image_size: 128
