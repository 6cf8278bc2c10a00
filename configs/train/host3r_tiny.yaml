# Training recipe of the shipped model assets/models/host3r-tiny.safetensors (train/README.md):
# from scratch on Multi-View ObMan shards (configs/datagen/mv_obman.yaml family), 2 CPU cores.
model: configs/model/host3r_tiny.yaml
init: ""
seed: 1
data:
  resolutions: [[128, 96], [96, 128]]
  max_zoom: 1.3
  min_covisibility: 0.15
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
  steps: 3000         # ~1.5 h at ~2.4 pairs/s on the loaded 2-core machine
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
