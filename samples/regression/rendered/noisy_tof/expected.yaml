format: gantrycal-expected/1
exit_code: 0
rotation: [[0.999016352462, -0.0155703605579, -0.0415197710224], [-0.0142819758419, -0.999412717832, 0.0311487496064], [-0.0419803844635, -0.0305251258489, -0.998652023486]]
translation: [48.1901336816, -31.5777282072, 62.3812936627]
check_mean_mm: 0.082312172213
check_max_mm: 0.151700182455
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
