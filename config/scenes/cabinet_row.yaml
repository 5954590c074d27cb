# A row of six large cabinets standing side by side with 1-5 cm gaps, in front of a wall.
# The camera drives along the row 1.2-3 m from the front faces, looking ahead and back (yaw 60-120 deg).
frame_id: map
catalog_file: ../catalog.yaml
floor: {height: 0.0, color: [0.62, 0.62, 0.58]}
walls:
  - {from: [-2.0, 1.0], to: [6.5, 1.0], height: 3.0, thickness: 0.2}
enclosures:
  - row:
      class: cabinet_large
      start: [0.0, 0.0]       # centre of the first cabinet; it stands on the floor
      direction_deg: 0.0      # the row runs along +x; front faces look along -y
      count: 6
      gap_m: [0.01, 0.03, 0.02, 0.05, 0.015]
      name_prefix: cabinet
camera:
  loop: true
  path:
    - {t: 0.0,  position: [-0.8, -1.6, 1.3], yaw_deg: 60.0,  pitch_deg: 10.0}
    - {t: 8.0,  position: [2.0, -1.5, 1.3],  yaw_deg: 80.0,  pitch_deg: 12.0}
    - {t: 14.0, position: [5.2, -1.8, 1.4],  yaw_deg: 120.0, pitch_deg: 10.0}
    - {t: 18.0, position: [4.8, -3.3, 1.5],  yaw_deg: 105.0, pitch_deg: 8.0}
    - {t: 26.0, position: [0.0, -3.2, 1.3],  yaw_deg: 75.0,  pitch_deg: 5.0}
    - {t: 30.0, position: [-0.8, -1.6, 1.3], yaw_deg: 60.0,  pitch_deg: 10.0}
