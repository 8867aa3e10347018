format: gantrycal-expected/1
exit_code: 0
rotation: [[0.999014720702, -0.0152878958972, -0.0416637499365], [-0.0139789888135, -0.999405101392, 0.0315282600833], [-0.0421209649876, -0.0309147788471, -0.998634117561]]
translation: [48.1715305606, -31.7982937106, 62.4105004878]
check_mean_mm: 0.0833124644244
check_max_mm: 0.139530151814
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
