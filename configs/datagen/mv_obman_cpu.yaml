# Multi-View ObMan at CPU-training sizes: the data the shipped host3r-tiny model is trained on
# (the trainer crops/rescales to 128x96 and 96x128). Keys not listed take the defaults of
# datagen/mv_obman_options.h (same as configs/datagen/mv_obman.yaml).
# host3r datagen generate --config configs/datagen/mv_obman_cpu.yaml --out DIR --workers 2
# Validation / held-out objects and grasps: the same with --set seed=2.
seed: 1
scenes: 6000
cameras:
  views_per_scene: 8
  distance_m: [0.25, 0.55]   # closer than the 512x384 recipe: the hand-object fills more of a small image
intrinsics:
  fov_deg: [35, 65]
  resolutions: [[160, 120], [120, 160], [128, 128]]
rejection:
  min_hand_pixels: 60
  min_object_pixels: 60
storage:
  scenes_per_shard: 50
  deflate_level: 3
