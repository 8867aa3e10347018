format: gantrycal-expected/1
exit_code: 0
rotation: [[0.999007780687, -0.0155431071513, -0.041735667551], [-0.0142324976341, -0.999401839967, 0.031518221415], [-0.0422005940354, -0.0308929456373, -0.998631431396]]
translation: [48.2245271013, -31.7366001186, 62.4128837203]
check_mean_mm: 0.093060163085
check_max_mm: 0.165121733342
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.05
  translation_mm: 0.5
