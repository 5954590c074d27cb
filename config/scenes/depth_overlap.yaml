# The paper's overlap cases (its Fig. 8 and 9): a disconnector in front of a circuit breaker, inside the
# breaker's box, and a robot ramp in front of a transformer, inside the transformer's box.
# Camera still at 1.2 m, pitched 12 deg down, looking along +x. Used by test_box_depth_scenes.
frame_id: map
floor: {height: 0.0}
equipment:
  - {class: circuit_breaker, shape: box, dimensions: [0.8, 1.0, 1.8], position: [2.9, 1.0], name: circuit_breaker}
  - {class: disconnector, shape: cylinder, radius: 0.07, height: 1.9, position: [1.75, 0.72], name: disconnector}
  - {class: transformer, shape: box, dimensions: [1.5, 2.4, 2.2], position: [4.75, -1.2], name: transformer}
  - {class: robot_ramp, shape: box, dimensions: [0.8, 1.2, 0.5], position: [3.2, -1.0], name: robot_ramp}
camera:
  loop: false
  path:
    - {t: 0.0, position: [0.0, 0.0, 1.2], yaw_deg: 0.0, pitch_deg: 12.0}
