format: gantrycal-expected/1
exit_code: 0
rotation: [[0.998987903393, -0.0158977988405, -0.0420764645187], [-0.0145798481397, -0.999399095049, 0.0314464122571], [-0.0425511092991, -0.030801116987, -0.998619394109]]
translation: [48.3422539405, -31.6978603167, 62.3795200037]
check_mean_mm: 0.097417655495
check_max_mm: 0.177628248448
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
