format: gantrycal-dataset/1
units: mm
sensor:
  depth_units: 1e-300
  intrinsics: {fx: 10.0, fy: 10.0, cx: 3.5, cy: 2.5}
board:
  pattern: chessboard
  rows: 7
  cols: 9
  spacing: 15.0
captures:
  - id: origin
    cloud: ../pcd/good_ascii.pcd
    robot: [270.0, 370.0, 347.0]
  - id: x
    depth: ../img/depth16.png
    image: ../img/grey8.png
    robot: [330.0, 370.0, 347.0]
  - id: y
    cloud: ../pcd/good_compressed.pcd
    robot: [270.0, 430.0, 347.0]
contacts:
  - marker: [0, 0]
    base: [300.0, 400.0, 4.0]
  - marker: [6, 8]
    base: [420.0, 490.0, 4.0]
