# Official DUSt3R ViTLarge_BaseDecoder_224_linear (532,342,784 parameters).
patch_size: 16
enc_dim: 1024
enc_depth: 24
enc_heads: 16
dec_dim: 768
dec_depth: 12
dec_heads: 12
mlp_ratio: 4
rope_base: 100
head: linear
resize: short_side
image_size: 224
