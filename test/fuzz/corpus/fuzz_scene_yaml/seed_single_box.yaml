# One large cabinet on the floor, seen from 1.5-3 m by a camera moving gently in front of it.
# Map frame: z up, floor at z = 0; the cabinet's front face looks along -y.
frame_id: map
catalog_file: ../catalog.yaml
floor: {height: 0.0, color: [0.62, 0.62, 0.58]}
enclosures:
  - {class: cabinet_large, position: [0.0, 0.0], yaw_deg: 0.0, name: cabinet}
camera:
  loop: true
  path:  # the last keyframe repeats the first, so the 20 s loop is seamless
    - {t: 0.0,  position: [-0.6, -2.4, 1.3], yaw_deg: 76.0,  pitch_deg: 7.0}
    - {t: 5.0,  position: [0.5, -1.9, 1.4],  yaw_deg: 104.0, pitch_deg: 11.0, roll_deg: 3.0}
    - {t: 10.0, position: [1.0, -2.9, 1.2],  yaw_deg: 109.0, pitch_deg: 4.0}
    - {t: 15.0, position: [-0.3, -3.2, 1.5], yaw_deg: 85.0,  pitch_deg: 9.0, roll_deg: -3.0}
    - {t: 20.0, position: [-0.6, -2.4, 1.3], yaw_deg: 76.0,  pitch_deg: 7.0}
