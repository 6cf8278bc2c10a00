# Phase 3 of the shipped model's recipe (train/README.md): fine-tuned from the phase-2 weights
# (host3r_tiny_phase2.yaml run to step 23,000: `--set init=RUN/model.safetensors`) on
# hand-object crops (data.crop: hand-object): each view is cropped around the principal point
# and zoomed until the hand and object fill it, as `host3r infer --crop hand-object` does with
# the masks of a video. Pairs over all relative rotations again.
# Data: shards of configs/datagen/mv_obman_cpu.yaml (seed 1; validation seed 2), 2 CPU cores.
model: configs/model/host3r_tiny.yaml
init: ""
seed: 3
data:
  resolutions: [[128, 96], [96, 128]]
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
  steps: 18000
  lr: 3.0e-4
  min_lr: 1.0e-6
  warmup_steps: 200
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
