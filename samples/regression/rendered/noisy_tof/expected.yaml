format: gantrycal-expected/1
exit_code: 0
rotation: [[0.999016343405, -0.0155705447097, -0.0415199198888], [-0.0142825857386, -0.999413028039, 0.0311385152252], [-0.0419803925035, -0.0305148738037, -0.998652336462]]
translation: [48.190149532, -31.5735237929, 62.3816303379]
check_mean_mm: 0.0823645048596
check_max_mm: 0.151736455258
tolerance:
  rotation_deg: 0.005
  translation_mm: 0.04
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
