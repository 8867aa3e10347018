format: gantrycal-expected/1
exit_code: 0
rotation: [[0.998984407373, -0.0160544988821, -0.0420999630759], [-0.014752383033, -0.999408661882, 0.0310595194833], [-0.0425737127838, -0.0304069008833, -0.99863051193]]
translation: [48.4163758636, -31.5848802063, 62.4206005634]
check_mean_mm: 0.0991002294281
check_max_mm: 0.177354935537
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
