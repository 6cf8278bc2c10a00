# Phase 2 of the shipped model's recipe (train/README.md): resumed from phase 1
# (configs/train/host3r_tiny.yaml, 3000 steps over all relative rotations) with pairs limited to
# small and medium baselines, as between the nearby frames of a video.
# Data: shards of configs/datagen/mv_obman_cpu.yaml (seed 1; validation seed 2), 2 CPU cores.
model: configs/model/host3r_tiny.yaml
init: ""
seed: 1
data:
  resolutions: [[128, 96], [96, 128]]
  max_zoom: 1.3
  min_covisibility: 0.15
  max_rotation_deg: 60
  rotation_bins: 4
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
  steps: 7000          # resumed at step 3000; 4000 more
  lr: 3.0e-4
  min_lr: 1.0e-6
  warmup_steps: 150
  beta1: 0.9
  beta2: 0.95
  weight_decay: 0.05
  clip_grad_norm: 1.0
  alpha: 0.2
  max_bad_steps: 10
run:
  log_every: 10
  checkpoint_every: 250
  keep_last: 3
  val_every: 500
  val_pairs: 48
  max_minutes: 0
  threads: 0
