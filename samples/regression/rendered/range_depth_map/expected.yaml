format: gantrycal-expected/1
exit_code: 0
rotation: [[0.999001164487, -0.0158980638923, -0.0417603270804], [-0.0146043133711, -0.999409426672, 0.0311048534896], [-0.0422301714932, -0.0304639039541, -0.998643361352]]
translation: [48.2660875206, -31.5845271317, 62.4536854592]
check_mean_mm: 0.088916596546
check_max_mm: 0.20732270452
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
