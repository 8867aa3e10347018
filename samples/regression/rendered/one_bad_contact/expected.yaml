format: gantrycal-expected/1
exit_code: 0
rotation: [[0.999032431552, -0.0157541456399, -0.0410610229187], [-0.0144585744688, -0.999394095457, 0.0316605683633], [-0.0415349290634, -0.0310362507387, -0.998654895751]]
translation: [48.0011606439, -31.8139882391, 62.4375184834]
check_mean_mm: 0.0965139037495
check_max_mm: 0.182264688851
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
