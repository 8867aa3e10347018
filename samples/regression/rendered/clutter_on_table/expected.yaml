format: gantrycal-expected/1
exit_code: 0
rotation: [[0.999024619674, -0.0163169235823, -0.0410312964713], [-0.0150074728126, -0.999374504848, 0.0320214743354], [-0.0415281235441, -0.031374465153, -0.998644610405]]
translation: [47.9321147082, -31.9896091498, 62.3922679899]
check_mean_mm: 0.0903133620615
check_max_mm: 0.22316163991
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
