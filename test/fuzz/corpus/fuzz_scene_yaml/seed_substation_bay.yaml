# A cluttered substation bay: a row of five relay cabinets and a row of three switchgear panels (1-5 cm
# gaps), white instrument boxes on the floor, on a cabinet and on a pedestal (some rotated), a small
# cabinet, a wall-mounted junction box, a transformer with bushings, pipes, a cable tray and posts that
# partly occlude the enclosures, and walls. The camera loops in 27 s at 0.9-5.8 m, yaw up to 60 deg off
# the row normal and pitch up to 58 deg down; close views cut enclosures at the image border.
# Map frame: z up, floor at z = 0; the rows run along +x with their front faces looking along -y.
frame_id: map
catalog_file: ../catalog.yaml
floor: {height: 0.0, color: [0.60, 0.60, 0.56]}
walls:
  - {name: back_wall,  from: [-2.5, 1.5], to: [10.0, 1.5], height: 4.0, thickness: 0.2}
  - {name: left_wall,  from: [-2.5, -7.0], to: [-2.5, 1.5], height: 4.0, thickness: 0.2}
  - {name: right_wall, from: [10.0, 1.5], to: [10.0, -7.0], height: 4.0, thickness: 0.2, color: [0.74, 0.72, 0.66]}
enclosures:
  - row:  # ids 1-5
      class: cabinet_large
      start: [0.0, 0.0]
      direction_deg: 0.0
      count: 5
      gap_m: [0.02, 0.01, 0.04, 0.03]
      name_prefix: relay_cabinet
  - row:  # ids 6-8; centre y = 0.15 puts their front faces in line with the cabinets' (y = -0.3)
      class: switchgear
      start: [5.0, 0.15]
      count: 3
      gap_m: [0.03, 0.05]
      color: [0.55, 0.62, 0.70]
      name_prefix: switchgear
  # ids 9-12: white boxes on top of relay_cabinet_2, on the floor, on the pedestal and near the switchgear.
  - {class: white_box, position: [0.82, -0.05, 2.11], yaw_deg: 15.0, color: [0.95, 0.95, 0.93], name: box_on_cabinet}
  - {class: white_box, position: [1.6, -1.6], yaw_deg: 30.0, color: [0.95, 0.95, 0.93], name: box_on_floor}
  - {class: white_box, position: [3.2, -1.5, 0.91], yaw_deg: -40.0, color: [0.95, 0.95, 0.93], name: box_on_pedestal}
  - {class: white_box, position: [6.1, -1.1], yaw_deg: 60.0, color: [0.95, 0.95, 0.93], name: box_by_switchgear}
  - {class: cabinet_small, position: [8.6, -2.0], yaw_deg: -60.0, name: marshalling_cabinet}         # id 13
  - {class: junction_box, position: [-2.3, -1.0, 1.5], yaw_deg: 90.0, color: [0.70, 0.72, 0.74], name: junction_box}  # id 14
clutter:
  - cylinder: {name: transformer_tank, radius: 0.7, height: 2.0, position: [8.7, 0.3], color: [0.42, 0.48, 0.40]}
  - cylinder: {name: bushing_1, radius: 0.06, height: 0.6, position: [8.4, 0.3, 2.3], color: [0.55, 0.35, 0.25]}
  - cylinder: {name: bushing_2, radius: 0.06, height: 0.6, position: [8.7, 0.3, 2.3], color: [0.55, 0.35, 0.25]}
  - cylinder: {name: bushing_3, radius: 0.06, height: 0.6, position: [9.0, 0.3, 2.3], color: [0.55, 0.35, 0.25]}
  - cylinder: {name: vertical_pipe, radius: 0.08, height: 3.5, position: [2.9, -0.8], color: [0.65, 0.30, 0.20]}
  - cylinder: {name: conduit, radius: 0.06, height: 4.2, axis: [1, 0, 0], position: [1.65, -0.55, 0.3]}
  - box: {name: cable_tray, dimensions: [4.2, 0.3, 0.08], position: [1.65, -0.2, 2.6], color: [0.50, 0.50, 0.52]}
  - box: {name: pedestal, dimensions: [0.6, 0.5, 0.8], position: [3.2, -1.5], color: [0.35, 0.30, 0.25]}
  - box: {name: breaker_base, dimensions: [0.5, 0.5, 1.0], position: [4.3, -2.5], yaw_deg: 20.0}
  - cylinder: {name: breaker_pole, radius: 0.12, height: 0.9, position: [4.3, -2.5, 1.45], color: [0.60, 0.40, 0.30]}
  - cylinder: {name: post_1, radius: 0.05, height: 1.0, position: [-1.0, -2.0], color: [0.85, 0.70, 0.10]}
  - cylinder: {name: post_2, radius: 0.05, height: 1.0, position: [0.5, -3.8], color: [0.85, 0.70, 0.10]}
equipment:  # for BoxDepth (detections topic); labelled after the enclosures, never seen by the cuboid chain
  - {class: disconnector, shape: cylinder, radius: 0.07, height: 1.9, position: [7.9, 0.9], name: disconnector}
  - {class: trench, shape: box, dimensions: [2.0, 0.5, 0.02], position: [4.0, -4.0], color: [0.25, 0.25, 0.25], name: trench}
camera:
  loop: true
  path:  # the last keyframe repeats the first, so the loop is seamless
    - {t: 0.0,  position: [-1.5, -3.0, 1.6], yaw_deg: 44.0,  pitch_deg: 5.0}   # overview of the cabinets, 3-4 m
    - {t: 3.5,  position: [0.9, -2.3, 1.2],  yaw_deg: 45.0,  pitch_deg: 48.0}  # down onto the box on the floor
    - {t: 6.5,  position: [2.05, -1.0, 1.5], yaw_deg: 90.0,  pitch_deg: 0.0}   # 0.7 m from the gap between two cabinets
    - {t: 9.5,  position: [3.2, -2.0, 1.7],  yaw_deg: 90.0,  pitch_deg: 58.0}  # steeply down onto the pedestal
    - {t: 13.0, position: [5.5, -3.5, 1.5],  yaw_deg: 82.0,  pitch_deg: 6.0}   # the switchgear row
    - {t: 16.5, position: [7.5, -4.5, 1.6],  yaw_deg: 66.0,  pitch_deg: 16.0}  # transformer and small cabinet
    - {t: 20.0, position: [4.0, -5.3, 2.0],  yaw_deg: 114.0, pitch_deg: -1.0}  # far view, about 5 m
    - {t: 23.5, position: [0.5, -3.5, 1.6],  yaw_deg: 138.0, pitch_deg: 2.0}   # the junction box on the left wall
    - {t: 27.0, position: [-1.5, -3.0, 1.6], yaw_deg: 44.0,  pitch_deg: 5.0}
