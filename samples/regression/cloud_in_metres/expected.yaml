format: gantrycal-expected/1
exit_code: 0
rotation: [[0.998975928212, -0.0160292340874, -0.0423102648098], [-0.0147345850802, -0.999418943707, 0.0307354349722], [-0.0427783456461, -0.0300805354837, -0.998631651075]]
translation: [48.4679398643, -31.4262639509, 62.4330472207]
check_mean_mm: 0.0769649259984
check_max_mm: 0.1341538259
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
