format: gantrycal-expected/1
exit_code: 0
rotation: [[0.998976586649, -0.0160290465624, -0.0422947868361], [-0.014734590158, -0.999418747014, 0.0307418277002], [-0.0427629650525, -0.0300871697534, -0.998632109956]]
translation: [48.4615541784, -31.4287121192, 62.4323660726]
check_mean_mm: 0.076839394128
check_max_mm: 0.133143953762
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
