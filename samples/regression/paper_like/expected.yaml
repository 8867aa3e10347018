format: gantrycal-expected/1
exit_code: 0
rotation: [[0.999010593133, -0.0157109299719, -0.0416053060054], [-0.0143771861926, -0.99937917717, 0.032164526366], [-0.0420848111029, -0.0315345353317, -0.998616263515]]
translation: [48.211875893, -32.0145979274, 62.3554849751]
check_mean_mm: 0.0955731096389
check_max_mm: 0.186832974252
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
