# An equipment yard for BoxDepth: the depth-estimation paper's six classes (transformer, circuit breakers,
# oil-level gauge, disconnectors, trench, robot ramp) as boxes and cylinders, with its overlap cases
# (a disconnector in front of a breaker, a ramp in front of the transformer). The camera drives towards
# the equipment and back (24 s loop), coming within about 1.1 m of the front disconnector.
# Map frame: z up, floor at z = 0.
frame_id: map
floor: {height: 0.0}
walls:
  - {name: back_wall, from: [9.0, -6.0], to: [9.0, 6.0], height: 3.0}
equipment:
  - {class: transformer, shape: box, dimensions: [1.5, 2.4, 2.2], position: [6.5, -1.6], name: transformer}
  - {class: oil_level_gauge, shape: cylinder, radius: 0.12, height: 0.12, position: [5.7, -1.6, 1.9], name: oil_gauge}
  - {class: robot_ramp, shape: box, dimensions: [0.8, 1.2, 0.5], position: [4.8, -1.3], name: robot_ramp}
  - {class: circuit_breaker, shape: box, dimensions: [0.8, 1.0, 1.8], position: [5.0, 1.4], name: circuit_breaker_1}
  - {class: circuit_breaker, shape: box, dimensions: [0.8, 1.0, 1.8], position: [6.6, 2.6], name: circuit_breaker_2}
  - {class: disconnector, shape: cylinder, radius: 0.07, height: 1.9, position: [3.9, 1.1], name: disconnector_1}
  - {class: disconnector, shape: cylinder, radius: 0.07, height: 1.9, position: [5.6, 3.0], name: disconnector_2}
  - {class: trench, shape: box, dimensions: [0.6, 3.0, 0.04], position: [3.0, -2.6], color: [0.25, 0.25, 0.25], name: trench}
camera:
  loop: true
  path:  # the last keyframe repeats the first
    - {t: 0.0,  position: [0.0, 0.3, 1.2], yaw_deg: 0.0,  pitch_deg: 10.0}
    - {t: 12.0, position: [2.7, 0.9, 1.2], yaw_deg: 5.0,  pitch_deg: 10.0}
    - {t: 24.0, position: [0.0, 0.3, 1.2], yaw_deg: 0.0,  pitch_deg: 10.0}
