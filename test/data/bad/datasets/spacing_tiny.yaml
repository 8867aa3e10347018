format: gantrycal-dataset/1
units: mm
sensor:
  cloud_units: mm
board:
  pattern: chessboard
  rows: 7
  cols: 9
  spacing: 1.5e-301
captures:
  - id: origin
    cloud: ../pcd/good_ascii.pcd
    robot: [270.0, 370.0, 347.0]
  - id: x
    cloud: ../pcd/good_binary.pcd
    robot: [330.0, 370.0, 347.0]
  - id: y
    cloud: ../pcd/good_compressed.pcd
    robot: [270.0, 430.0, 347.0]
contacts:
  - marker: [0, 0]
    base: [300.0, 400.0, 4.0]
  - marker: [6, 8]
    base: [420.0, 490.0, 4.0]
