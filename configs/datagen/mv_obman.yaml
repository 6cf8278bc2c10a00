# Multi-View ObMan: the training set of the method (datagen/mv_obman_options.h documents each key).
# host3r datagen generate --config configs/datagen/mv_obman.yaml --out DIR [--scenes N] [--shard i/n] [--workers K]
seed: 1
scenes: 10000
hand: open                 # 'open' (shipped CC0 hand), an open-hand asset .txt or a MANO .npz
grasp_max_attempts: 16
hand_shape:                # per-scene hand shape; the grasp is synthesised with it
  scale: [0.9, 1.1]        # open hand: overall size factor
  finger_length: [0.92, 1.08]  # open hand: per-finger length factor
  mano_beta_std: 1.0       # MANO: betas ~ N(0, std^2), clipped to +- mano_beta_max
  mano_beta_max: 2.0
objects:
  source: procedural       # or a folder of meshes; sub-folder names are categories
  categories: []           # empty = all
  size_m: [0.06, 0.22]
cameras:
  views_per_scene: 16
  distance_m: [0.35, 0.9]
  azimuth_deg: [0, 360]
  elevation_deg: [-60, 60]
  roll_deg: [-30, 30]
  look_at_jitter_m: 0.03
intrinsics:
  fov_deg: [35, 75]
  principal_point_jitter: 0.05
  resolutions: [[512, 384], [384, 512], [224, 224]]
appearance:
  ambient: [0.35, 0.9]
  sh_variation: 0.4
  directional_lights: [1, 3]
  light_intensity: [0.3, 1.2]
  object_tint: 0.3
  procedural_probability: 0.3
  skin_tone: [0, 1]
  specular: [0, 0.3]
  texture_style: category   # or one style for every procedural object (product: printed packaging)
  product_texture_probability: 0   # with 'category': share of scenes with the product style
  texture_size: 256
  skin_detail: 0            # skin texture on the hand (darkening amplitude, 0..0.5)
occluder:
  forearm_probability: 0.5
  forearm_length_m: [0.12, 0.25]
  forearm_radius_m: [0.025, 0.035]
rejection:
  min_hand_pixels: 100
  min_object_pixels: 100
  min_object_visibility: 0.2
  max_view_attempts: 8
  max_scene_attempts: 8
  require_valid_grasp: true
storage:
  scenes_per_shard: 8
  deflate_level: 4
sequence:
  scene: 0
  frames: 60
  turns: 1.0
  tilt_deg: 20
  wobble_deg: 5
  distance_m: 0.5
  fov_deg: 55
  resolution: [512, 384]
