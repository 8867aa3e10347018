format: gantrycal-expected/1
exit_code: 0
rotation: [[0.999012336458, -0.0157110762467, -0.0415633695521], [-0.0143777787742, -0.999378496834, 0.0321853933194], [-0.0420432049548, -0.0315560160473, -0.998617337506]]
translation: [48.1947585195, -32.023105904, 62.354357699]
check_mean_mm: 0.0960107198972
check_max_mm: 0.187229550966
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
