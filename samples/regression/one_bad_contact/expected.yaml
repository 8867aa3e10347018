format: gantrycal-expected/1
exit_code: 0
rotation: [[0.999032150287, -0.0157546173157, -0.0410676846985], [-0.0144587107635, -0.999393995662, 0.0316636560946], [-0.041541646288, -0.0310392246594, -0.998654523925]]
translation: [48.003988112, -31.8152724378, 62.4381723347]
check_mean_mm: 0.0962784665322
check_max_mm: 0.180777807991
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
truth:
  rotation_deg: 0.1
  translation_mm: 0.6
