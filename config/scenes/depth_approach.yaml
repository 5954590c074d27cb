# BoxDepth's rostest: the camera drives up to a disconnector (from 2.9 m to 0.9 m) and back in 8 s, next to
# a circuit breaker and a trench, so a proximity alert enters and clears.
frame_id: map
floor: {height: 0.0}
equipment:
  - {class: disconnector, shape: cylinder, radius: 0.1, height: 1.8, position: [3.0, 0.0], name: disconnector}
  - {class: circuit_breaker, shape: box, dimensions: [0.8, 1.0, 1.8], position: [4.5, -1.6], name: circuit_breaker}
  - {class: trench, shape: box, dimensions: [3.0, 0.6, 0.04], position: [3.0, 1.2], name: trench}
camera:
  loop: true
  path:
    - {t: 0.0, position: [0.0, 0.0, 1.0], yaw_deg: 0.0, pitch_deg: 8.0}
    - {t: 4.0, position: [2.0, 0.0, 1.0], yaw_deg: 0.0, pitch_deg: 8.0}
    - {t: 8.0, position: [0.0, 0.0, 1.0], yaw_deg: 0.0, pitch_deg: 8.0}
