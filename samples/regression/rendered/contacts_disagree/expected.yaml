format: gantrycal-expected/1
exit_code: 1
error_contains: contact
tolerance:
  rotation_deg: 0.002
  translation_mm: 0.01
  check_mm: 0.005
