format: gantrycal-expected/1
exit_code: 0
rotation: [[0.999012775009, -0.0156927904945, -0.0415597364671], [-0.0143708317356, -0.9993871532, 0.0319186029419], [-0.0420351586645, -0.0312898441197, -0.998626051679]]
translation: [48.2053104612, -31.8801788802, 62.418196828]
check_mean_mm: 0.107308374654
check_max_mm: 0.197194997648
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
