# Official DUSt3R ViTLarge_BaseDecoder_512_dpt (571,171,208 parameters).
patch_size: 16
enc_dim: 1024
enc_depth: 24
enc_heads: 16
dec_dim: 768
dec_depth: 12
dec_heads: 12
mlp_ratio: 4
rope_base: 100
head: dpt
dpt_layer_dims: [96, 192, 384, 768]
dpt_feature_dim: 256
dpt_last_dim: 128
resize: long_side
image_size: 512
