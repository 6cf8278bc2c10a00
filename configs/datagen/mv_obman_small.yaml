# A small CPU-sized Multi-View ObMan for tests and CI (seconds on llvmpipe).
seed: 7
scenes: 6
grasp_max_attempts: 4
cameras:
  views_per_scene: 4
intrinsics:
  resolutions: [[96, 72], [64, 64]]
rejection:
  min_hand_pixels: 20
  min_object_pixels: 20
  min_object_visibility: 0.1
  require_valid_grasp: false
storage:
  scenes_per_shard: 2
  deflate_level: 1
sequence:
  frames: 8
  resolution: [96, 72]
