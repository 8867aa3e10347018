format: gantrycal-expected/1
exit_code: 0
rotation: [[0.999001164828, -0.0158980635657, -0.0417603190476], [-0.0146043129447, -0.999409426424, 0.0311048616443], [-0.0422301635743, -0.0304639122464, -0.998643361433]]
translation: [48.2660842515, -31.5845304504, 62.4536854924]
check_mean_mm: 0.0889164739563
check_max_mm: 0.20732280405
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
