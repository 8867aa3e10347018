format: gantrycal-dataset/1
sensor:
  cloud_units: m
board:
  pattern: asymmetric_circles
  rows: 11
  cols: 4
  spacing: 40.0
captures:
  - id: p0
    cloud: "captures/p 0.pcd"
    robot: [1e2, 2.0e2, -3.5]
  - id: p1
    cloud: captures/p1.pcd
    robot: [160, 200, -3.5]
  - id: p2
    cloud: captures/p2.pcd
    robot: [100, 260, -3.5]
contacts:
  - marker: [10, 3]
    base: [0.5, 0.25, 0.125]
