format: gantrycal-expected/1
exit_code: 0
rotation: [[0.998999911366, -0.0156804109107, -0.0418724468349], [-0.0143690598436, -0.999402438569, 0.0314371738741], [-0.0423403732798, -0.0308040662195, -0.998628260313]]
translation: [48.3092756161, -31.701888159, 62.3921172982]
check_mean_mm: 0.0870651866273
check_max_mm: 0.137956344524
c_axis:
  sensor: after_c
  direction: [0.00524515350468, -0.00354194176346, 0.999979971306]
  tcp_offset: [29.9952459728, 10.0019851476, -0.121905662237]
  encoder_scale: 1.00099989927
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
  c_axis_deg: 0.015
  tcp_offset_mm: 0.1
  encoder_scale: 2.5e-05
