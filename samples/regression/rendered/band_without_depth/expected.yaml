format: gantrycal-expected/1
exit_code: 0
rotation: [[0.998984405332, -0.0160544989046, -0.0421000114997], [-0.014752383643, -0.999408663376, 0.0310594711029], [-0.0425737604659, -0.0304068517487, -0.998630511394]]
translation: [48.4163955699, -31.5848605178, 62.4206003461]
check_mean_mm: 0.0991010875228
check_max_mm: 0.177357079917
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
