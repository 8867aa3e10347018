format: gantrycal-expected/1
exit_code: 0
rotation: [[0.999005104106, -0.0154736673841, -0.0418254418695], [-0.0141680281846, -0.999408530576, 0.031334581365], [-0.0422855642891, -0.0307108226795, -0.998633454488]]
translation: [48.2554992852, -31.6482600014, 62.4035822533]
check_mean_mm: 0.0843849944887
check_max_mm: 0.134481263198
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
