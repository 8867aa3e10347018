format: gantrycal-expected/1
exit_code: 0
rotation: [[0.99901327069, -0.0152897249864, -0.0416978332136], [-0.0139806398768, -0.99940573333, 0.0315074895151], [-0.0421547944308, -0.0308934377619, -0.99863335054]]
translation: [48.1852551246, -31.7898073596, 62.4090501869]
check_mean_mm: 0.0833093376177
check_max_mm: 0.137813663392
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
