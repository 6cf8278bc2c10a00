# bench/e2e's SHOWMe-like videos (issue: a benchmark that looks like SHOWMe): the grasps and
# turntable of configs/demo/sequence.yaml (same seeds give the same object shape, size, grasp
# and camera path), rendered at SHOWMe's 1280x720 with printed-packaging textures on the
# objects (appearance.texture_style: product, 1024-texel textures) and skin texture on the
# hand, so that a feature-based peer (COLMAP) finds on them what it finds on real videos. The
# network still sees its hand-object crop, so its cost does not change with the resolution.
seed: 1000
appearance:
  texture_style: product
  texture_size: 1024
  skin_detail: 0.25
  procedural_probability: 0.0
sequence:
  scene: 0
  frames: 60
  turns: 1.0
  tilt_deg: 20
  wobble_deg: 5
  distance_m: 0.4
  fov_deg: 69.4   # the 256x192 videos' vertical field of view (42.6 deg), so the hand-object fills as much of the height
  resolution: [1280, 720]
