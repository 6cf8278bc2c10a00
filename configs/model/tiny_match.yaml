# configs/model/tiny.yaml with a matching head (8-D descriptors and confidence; tests, smoke runs).
patch_size: 16
enc_dim: 64
enc_depth: 2
enc_heads: 2
dec_dim: 64
dec_depth: 2
dec_heads: 2
mlp_ratio: 4
rope_base: 100
head: dpt
dpt_layer_dims: [16, 32, 64, 64]
dpt_feature_dim: 32
dpt_last_dim: 16
desc_dim: 8
desc_conf: true
desc_mlp_ratio: 1
resize: long_side
image_size: 128
