format: gantrycal-expected/1
exit_code: 0
rotation: [[0.998956539125, -0.0156001256921, -0.0429239911782], [-0.0142968850677, -0.99943242613, 0.0305028634311], [-0.0433754771459, -0.029857355518, -0.9986125907]]
translation: [318.731845977, 338.657958183, 409.354837162]
check_mean_mm: 0.0732333625178
check_max_mm: 0.130868876387
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.15
  translation_mm: 1
