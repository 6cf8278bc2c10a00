# The demo's synthetic hand-object video (scripts/demo, bench/e2e): SHOWMe-like turntable of one
# grasp, sampled with the training recipe of configs/datagen/mv_obman_cpu.yaml but a seed the
# training data does not use (training: seed 1, validation: seed 2; demo and held-out
# benchmark: seed >= 1000), so the object instance and the grasp are new to the model.
seed: 1000
sequence:
  scene: 0
  frames: 60
  turns: 1.0
  tilt_deg: 20
  wobble_deg: 5
  distance_m: 0.4
  fov_deg: 55
  resolution: [256, 192]
