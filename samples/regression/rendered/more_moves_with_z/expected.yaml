format: gantrycal-expected/1
exit_code: 0
rotation: [[0.999004514896, -0.0154774635354, -0.0418381087086], [-0.0141710243111, -0.99940818318, 0.0313443051116], [-0.0422984785516, -0.0307202134671, -0.998632618733]]
translation: [48.2606493661, -31.6522489377, 62.4016872669]
check_mean_mm: 0.0842790363278
check_max_mm: 0.134492816656
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
