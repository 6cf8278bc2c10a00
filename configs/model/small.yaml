# CPU-trainable network with the DUSt3R layout: ViT-Tiny-like encoder, narrow decoder, DPT head.
patch_size: 16
enc_dim: 192
enc_depth: 6
enc_heads: 3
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
image_size: 224
