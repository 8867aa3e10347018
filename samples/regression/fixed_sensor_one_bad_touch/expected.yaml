format: gantrycal-expected/1
exit_code: 0
rotation: [[0.99895679412, -0.0155997608021, -0.042918188974], [-0.0142969303213, -0.999432591847, 0.0304974119923], [-0.0433695891758, -0.0298519985555, -0.998613006583]]
translation: [318.729544634, 338.660202974, 409.356332472]
check_mean_mm: 0.073246891649
check_max_mm: 0.130862318367
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.15
  translation_mm: 1
