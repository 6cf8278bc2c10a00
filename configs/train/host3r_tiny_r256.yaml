# The recipe of the shipped model's r256 legs (train/README.md "Train the shipped model"): host3r-tiny at
# 256x192 / 192x256 (configs/model/host3r_tiny_r256.yaml, 16x12 patch tokens) on hand-object
# crops over all relative rotations: the phase-3 recipe of configs/train/host3r_tiny_phase3.yaml
# with the 256 model and resolutions, lr 5e-5 and a 100-step warm-up, 3,500 steps from
# r256-c1's weights (`--set init=...`), on data where half the objects wear printed-packaging
# textures (configs/datagen/mv_obman_cpu_mixed.yaml; validation seed 2 of mv_obman_cpu.yaml);
# then two more legs of this config with --set optim.lr=3e-5 (seed 7) and 2e-5 (seed 8), and one
# more at 2e-5 (seed 9) with --set optim.pose_weight=0.1 (the relative-rotation term).
# Validate the shipped model with this config (its resolutions are the model's):
#   host3r train --eval-only --config configs/train/host3r_tiny_r256.yaml --weights assets/models/host3r-tiny.safetensors --val DIR
model: configs/model/host3r_tiny_r256.yaml
init: ""
seed: 5
data:
  resolutions: [[256, 192], [192, 256]]
  crop: hand-object
  crop_margin: 0.05
  max_zoom: 1.5
  min_covisibility: 0.15
  max_rotation_deg: 180
  rotation_bins: 6
  occlusion_bins: 3
  brightness: 0.25
  contrast: 0.25
  saturation: 0.25
  hue: 0.03
  symmetrize: true
  prefetch_batches: 3
optim:
  batch_size: 4        # 2 pairs x both orders
  accumulation: 1
  steps: 3500
  lr: 5.0e-5
  min_lr: 1.0e-6
  warmup_steps: 100
  beta1: 0.9
  beta2: 0.95
  weight_decay: 0.05
  clip_grad_norm: 1.0
  alpha: 0.2
  max_bad_steps: 10
run:
  log_every: 10
  checkpoint_every: 500
  keep_last: 3
  val_every: 1000
  val_pairs: 96
  max_minutes: 0
  threads: 0
