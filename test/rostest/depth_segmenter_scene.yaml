# The DepthSegmenter rostest's scene: a marshalling cabinet and a junction box on the floor in front of a wall, seen
# whole (nothing cut by the image border) by a camera swaying 2.6-3.2 m in front of them.
frame_id: map
catalog_file: ../../config/catalog.yaml
floor: {height: 0.0}
walls:
  - {name: back_wall, from: [-4.0, 1.5], to: [4.0, 1.5], height: 3.0, thickness: 0.2}
enclosures:
  - {class: cabinet_small, position: [0.0, 0.0], yaw_deg: 20.0, name: marshalling_cabinet}
  - {class: junction_box, position: [0.9, 0.2, 0.25], yaw_deg: -30.0, name: junction_box}
camera:
  loop: true
  path:
    - {t: 0.0, position: [0.2, -2.8, 1.0], yaw_deg: 90.0, pitch_deg: 8.0}
    - {t: 4.0, position: [0.8, -3.1, 1.1], yaw_deg: 98.0, pitch_deg: 10.0}
    - {t: 8.0, position: [0.2, -2.8, 1.0], yaw_deg: 90.0, pitch_deg: 8.0}
