format: gantrycal-expected/1
exit_code: 0
rotation: [[0.998986896447, -0.0158968480433, -0.0421007238486], [-0.0145785428839, -0.99939940519, 0.0314371594483], [-0.042575190119, -0.0307915431423, -0.998618662983]]
translation: [48.352268592, -31.6940524865, 62.3817667988]
check_mean_mm: 0.0973943243023
check_max_mm: 0.177058082964
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
