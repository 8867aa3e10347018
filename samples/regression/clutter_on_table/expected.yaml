format: gantrycal-expected/1
exit_code: 0
rotation: [[0.999023429794, -0.0163186925547, -0.0410595542643], [-0.0150100182239, -0.999375747018, 0.0319814888014], [-0.0415558187983, -0.0313339519745, -0.998644730311]]
translation: [47.9437558005, -31.9733476852, 62.393786412]
check_mean_mm: 0.0895840157357
check_max_mm: 0.220790174812
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
