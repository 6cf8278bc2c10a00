# Multi-View ObMan at CPU-training sizes with half the procedural objects in printed-packaging
# textures (appearance.product_texture_probability: 0.5; datagen/objects.h TextureStyle::kProduct):
# configs/datagen/mv_obman_cpu.yaml otherwise. Same seed, same scenes: every scene keeps the
# object shape, grasp and cameras of mv_obman_cpu.yaml, and a scene without the product style
# is that file's scene bit for bit. Why: the model trained on the category textures alone
# collapses on product-textured objects (bench/e2e at 1280x720, train/README.md).
# host3r datagen generate --config configs/datagen/mv_obman_cpu_mixed.yaml --out DIR --workers 2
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
appearance:
  product_texture_probability: 0.5
