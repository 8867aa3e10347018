format: gantrycal-expected/1
exit_code: 0
rotation: [[0.999012773982, -0.0156927916168, -0.0415597607264], [-0.0143708310733, -0.999387152432, 0.0319186272843], [-0.0420351832948, -0.0312898680841, -0.998626049891]]
translation: [48.205320334, -31.8801887868, 62.4181961]
check_mean_mm: 0.107308072056
check_max_mm: 0.197195079164
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
