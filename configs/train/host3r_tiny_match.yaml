# host3r-tiny + matching head (configs/model/host3r_tiny_match.yaml): the phase-3 recipe
# (host3r_tiny_phase3.yaml: hand-object crops, all relative rotations) continued from the
# shipped weights, the new head from its initialisation, with MASt3R's matching loss
# (train/matching_loss.h): regression + 0.075 x InfoNCE over 512 ground-truth correspondences
# per pair. Relative poses then come from the head's matches with each view's own pointmap
# (`host3r infer --relative-pose matches`, infer/match_pose.h).
model: configs/model/host3r_tiny_match.yaml
init: assets/models/host3r-tiny.safetensors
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
  matches_per_pair: 512
  prefetch_batches: 3
optim:
  batch_size: 4        # 2 pairs x both orders
  accumulation: 1
  steps: 18000
  lr: 1.0e-4
  min_lr: 1.0e-6
  warmup_steps: 500
  beta1: 0.9
  beta2: 0.95
  weight_decay: 0.05
  clip_grad_norm: 1.0
  alpha: 0.2
  max_bad_steps: 10
  matching_weight: 0.075
  matching_temperature: 0.05
  matching_alpha: 10.0
run:
  log_every: 10
  checkpoint_every: 500
  keep_last: 3
  val_every: 1000
  val_pairs: 96
  max_minutes: 0
  threads: 0
