# The depth-estimation paper's Table II situation: two disconnectors and a circuit breaker, apart in the
# image, at ground-truth distances of about 1.34, 2.74 and 3.40 m (mean range of the visible surface,
# see doc/box_depth.md). Camera still at 1.0 m, looking along +x. Used by test_box_depth_scenes.
frame_id: map
floor: {height: 0.0}
equipment:
  - {class: disconnector, shape: cylinder, radius: 0.08, height: 1.6, position: [1.287, 0.50], name: disconnector_1}
  - {class: circuit_breaker, shape: box, dimensions: [0.5, 0.6, 1.6], position: [2.843, -0.72], name: circuit_breaker}
  - {class: disconnector, shape: cylinder, radius: 0.08, height: 1.6, position: [3.439, 0.10], name: disconnector_2}
camera:
  loop: false
  path:
    - {t: 0.0, position: [0.0, 0.0, 1.0], yaw_deg: 0.0, pitch_deg: 0.0}
