# host3r-tiny: the shipped model (assets/models/host3r-tiny.safetensors), DUSt3R layout sized to
# train on 2 CPU cores: encoder 128 x 6 (2 heads of 64), decoders 128 x 4, DPT head;
# 5,551,752 parameters (22 MB float32). Trained at 128x96 / 96x128.
# Forward + backward + AdamW of a batch of 4 pairs at 128x96 on 2 threads: 0.98 s
# (vs 1.74 s for enc 192 x 6, configs/model/small.yaml; train/README.md has the numbers).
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
image_size: 128
