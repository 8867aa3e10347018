format: gantrycal-dataset/1
units: mm
mounting: eye_in_hand
sensor:
  cloud_units: auto
board:
  pattern: charuco
  squares_x: 7
  squares_y: 5
  square: 20
  marker: 15
  dictionary: DICT_6X6_250
tool_rotation: [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
captures:
  - {id: "a", cloud: /data/a.pcd, image: images/a.png, robot: [0, 0, 300]}
  - {id: "b", cloud: b.pcd, image: images/b.tiff, robot: [50.5, 0, 300]}
  - {id: "c", cloud: b.pcd, robot: [0, 50, 300.25]}
  - {id: "d", cloud: d.pcd, robot: [10, 20, 280]}
contacts:
  - {marker: 0, base: [1, 2, 3]}
  - {marker: 23, base: [101, 2, 3]}
checks:
  - {marker: 11, base: [51, 42, 3]}
