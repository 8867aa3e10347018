format: gantrycal-expected/1
exit_code: 0
rotation: [[0.99900100718, -0.0155967489244, -0.0418775485874], [-0.0142945722366, -0.999410430578, 0.031216285113], [-0.0423397314266, -0.0305864786249, -0.998634975588]]
translation: [48.3258982624, -31.5763474907, 62.4518502584]
check_mean_mm: 0.176467993139
check_max_mm: 0.429581950014
c_axis:
  sensor: before_c
  direction: [0.00368896419405, -0.00328808186389, 0.999987789956]
  tcp_offset: [29.9924557374, 9.86253261106, -0.0782132356837]
  encoder_scale: 1.00239221688
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
  c_axis_deg: 0.002
  tcp_offset_mm: 0.01
  encoder_scale: 1e-05
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
  c_axis_deg: 0.2
  tcp_offset_mm: 0.17
  encoder_scale: 0.0016
