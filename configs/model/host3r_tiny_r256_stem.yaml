# host3r_tiny_r256.yaml with a convolutional stem beside the patch projection (recipe-study
# variant "early convolutions", Xiao et al. 2021; train/README.md "Recipe study"): four 3x3
# stride-2 convolutions (16, 32, 64, 128 channels) + ReLU and a 1x1 convolution to enc_dim whose
# output is added to the patch tokens. The start is the shipped model with the stem added by
# `host3r convert --add-conv-stem 16,32,64,128 assets/models/host3r-tiny.safetensors OUT.safetensors`,
# which computes the same function (the 1x1 starts at zero) and carries this config.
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
conv_stem: [16, 32, 64, 128]
resize: long_side
image_size: 256
