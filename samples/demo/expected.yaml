format: gantrycal-expected/1
exit_code: 0
rotation: [[0.999008140877, -0.0155414685996, -0.0417276552797], [-0.0142305454705, -0.999401448985, 0.0315314976316], [-0.0421927249296, -0.0309064155322, -0.998631347116]]
translation: [48.221344688, -31.7421104181, 62.4137341907]
check_mean_mm: 0.0930881435382
check_max_mm: 0.165174041618
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.05
  translation_mm: 0.5
