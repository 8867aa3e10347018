# The mistakes corpus of issue 12 part 10: the mistakes a user makes at a cell, each made from a
# simulated dataset and a few edits, with what gantrycal must answer. Format and fields: README.md
# in this folder. Run by test/pipeline/test_mistakes.cpp (test_pipeline "[mistakes]").
format: gantrycal-mistakes/1
cases:
  # ---------------------------------------------------------------- which marker was touched
  - name: one_contact_wrong_index
    what: the only contact written [3, 5] for the [3, 4] touched, 12 checks (was exit 0, "checks mean 15.0 mm" and nothing else)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contact 3,4 --checks 12
    mutate:
      - contact_marker: {index: 0, to: [3, 5]}
    command: calibrate
    exit: 1
    words: ["the checks disagree with the calibration", "contacts[0] names [3, 5]", "touched at [3, 4]"]
  - name: contacts_rows_from_bottom
    what: 8 contacts with their rows counted from the bottom (r -> rows-1-r), the checks right (was exit 0, 4 of 8 agree, 90 mm off)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contacts 8 --checks 12
    mutate:
      - contacts_rows_from_bottom: true
    command: calibrate
    exit: 1
    words: ["rows are counted from the bottom", "gantrycal inspect", "renumber"]
  - name: contacts_and_checks_rows_from_bottom
    what: 8 contacts and 12 checks, all with their rows counted from the bottom
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contacts 8 --checks 12
    mutate:
      - contacts_rows_from_bottom: true
      - checks_rows_from_bottom: true
    command: calibrate
    exit: 1
    words: ["the contacts and checks agree when their rows are counted from the bottom", "gantrycal inspect"]
  - name: check_wrong_index
    what: checks[2] written [3, 6] for the [1, 1] touched, among 12 checks
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - check_marker: {index: 2, to: [3, 6]}
    command: calibrate
    exit: 1
    words: ["checks[2] was touched", "not [3, 6]", "write [1, 1]", "those checks are wrong, not the calibration"]
  - name: contact_wrong_index_of_4
    what: contacts[1] written [0, 6] for the [0, 8] touched, among 4 contacts (the other 3 still determine the answer)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - contact_marker: {index: 1, to: [0, 6]}
    command: calibrate
    exit: 0
    words: ["contacts[1] (marker [0, 6]) disagrees", "left out", "contacts[1] was touched", "write [0, 8]"]
  - name: one_contact_no_checks
    what: one contact and no checks (a wrong index would go unseen)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contact 3,4 --checks 0
    mutate:
      - drop_checks: true
    command: calibrate
    exit: 0
    words: ["rests on one contact", "cannot be verified", "touch 2 or more markers", "add checks"]

  # ---------------------------------------------------------------- units of the touches
  - name: one_contact_in_metres
    what: the only contact in metres, the 12 checks in mm (was exit 0, checks 379 mm)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contact 3,4 --checks 12
    mutate:
      - contact_scale: {index: 0, factor: 0.001}
    command: calibrate
    exit: 2
    words: ["contacts[0]", "metres", "multiply by 1000"]
  - name: contacts_in_cm
    what: every contact in centimetres (was only "no two contacts agree")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - contacts_scale: 0.1
    command: calibrate
    exit: 2
    words: ["'contacts'", "look like centimetres", "multiply by 10"]
  - name: contacts_in_inches
    what: every contact in inches
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - contacts_scale: 0.03937007874015748
    command: calibrate
    exit: 2
    words: ["'contacts'", "look like inches", "multiply by 25.4"]
  - name: checks_in_cm
    what: every check in centimetres, the contacts in mm
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - checks_scale: 0.1
    command: calibrate
    exit: 2
    words: ["'checks'", "look like centimetres", "multiply by 10"]

  # ---------------------------------------------------------------- robot positions
  - name: robot_positions_swapped
    what: the robot positions of captures x and y swapped (was "no two of the 4 contacts agree ... re-touch the markers")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - swap_robot: [x, y]
    command: calibrate
    exit: 1
    words: ["capture 'x' and capture 'y' look swapped", "exchange their robot positions"]
    absent: ["re-touch", "no two of the 4 contacts agree"]
  - name: robot_positions_swapped_6_captures
    what: the robot positions of captures x and y swapped among 6 captures (was "add captures moved at least 15546 mm")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --move 60,0,0 --move 0,60,0 --move 0,0,-40 --move -60,0,0 --move 0,-60,0
    mutate:
      - swap_robot: [x, y]
    command: calibrate
    exit: 1
    words: ["capture 'x' and capture 'y' look swapped", "exchange their robot positions"]
    absent: ["add a capture moved", "add captures moved", "re-touch", "stretch"]
  - name: robot_coordinate_mistyped
    what: capture y's robot Y mistyped by 2 mm (was "the robot moves are too short ... add a capture moved 537 mm", no capture named)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - robot_offset: {capture: y, by: [0, 2, 0]}
    command: calibrate
    exit: 1
    words: ["capture 'y'", "the robot says 62.00 mm", "the robot position of capture 'y' is off by about", "check its robot position"]
    absent: ["too short", "add a capture moved"]
  - name: board_partly_out_of_view_of_6
    what: 6 captures, the board partly out of view in capture x (was the whole run refused)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --move 60,0,0 --move 0,60,0 --move 0,0,-40 --move -60,0,0 --move 0,-60,0
    mutate:
      - blank_capture: {capture: x, side: left, fraction: 0.4}
    command: calibrate
    exit: 0
    words: ["capture 'x' is left out", "5 captures remain", "check that the whole board is in view"]

  # ---------------------------------------------------------------- the board definition
  - name: rows_cols_swapped
    what: rows and cols swapped in dataset.yaml, every touch inside both grids (was accepted, markers numbered rotated by 90 deg)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contact 0,0 --contact 6,0 --contact 0,6 --contact 6,6 --check 3,3 --check 1,5 --check 5,1 --check 2,2
    mutate:
      - swap_rows_cols: true
    command: calibrate
    exit: 2
    words: ["swap rows and cols", "board"]
    absent: ["re-touch"]
  - name: board_spacing_doubled
    what: board.spacing 30 for a 15 mm board (was "the robot moves are too short")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - board_spacing: 30
    command: calibrate
    exit: 2
    words: ["board.spacing is 30 mm", "markers are 15.", "set board.spacing: 15."]
    absent: ["too short"]
  - name: board_spacing_16_for_15
    what: board.spacing 16 for a 15 mm board (was silent); read as a print at 93.8 % against the robot's moves, the calibration not depending on it
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - board_spacing: 16
    command: calibrate
    exit: 0
    words: ["warning: the board is printed at 93.8 %", "15.000 mm apart, not 16", "set board.spacing: 15.000"]
  - name: board_printed_98_5
    what: the board printed at 98.5 % ("fit to page"), dataset.yaml declaring 15 mm
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --print-scale 0.985
    command: calibrate
    exit: 0
    words: ["warning: the board is printed at 98.5 %", "not 15", "print it again at 100 %"]
    absent: ["the sensor measures"]

  # ---------------------------------------------------------------- the sensor
  - name: cloud_mm_declared_m_validate
    what: "clouds in mm declared cloud_units m (was a warning, then \"ok: the dataset is valid\")"
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - cloud_units: m
    command: validate
    exit: 2
    words: ["cloud_units is m", "looks like millimetres", "cloud_units: mm"]
    absent: ["ok: the dataset is valid"]
  - name: cloud_mm_declared_m_calibrate
    what: clouds in mm declared cloud_units m, given to calibrate (was led by a segmentation error)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - cloud_units: m
    command: calibrate
    exit: 2
    words: ["cloud_units is m", "looks like millimetres", "cloud_units: mm"]
    absent: ["segment", "plane"]
  # ---------------------------------------------------------------- the cloud's frame (issue 25)
  - name: cloud_x_mirrored
    what: every cloud's x mirrored (a left-handed export), moves x, y (was PASS, 177 deg and 792 mm off, sigma 0.02 deg)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - transform_cloud: {capture: all, matrix: [[-1, 0, 0], [0, 1, 0], [0, 0, 1]]}
    command: calibrate
    exit: 2
    words: ["capture 'origin'", "the cloud's frame is left-handed", "x decreases along the image's columns", "negate x in every point", "ReverseX"]
    absent: ["PASS", "cloud_units"]
  - name: cloud_y_mirrored_validate
    what: every cloud's y mirrored, given to validate (was "ok")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - transform_cloud: {capture: all, matrix: [[1, 0, 0], [0, -1, 0], [0, 0, 1]]}
    command: validate
    exit: 2
    words: ["left-handed", "y decreases along the image's rows", "negate y in every point", "x along the image's columns, y along its rows, z forward"]
    absent: ["ok: the dataset is valid"]
  - name: cloud_opengl
    what: clouds in OpenGL's camera frame, y up and z backwards (validate said "ok" with depths of -400 mm)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - transform_cloud: {capture: all, matrix: [[1, 0, 0], [0, -1, 0], [0, 0, -1]]}
    command: validate
    exit: 2
    words: ["points lie at z < 0", "OpenGL's camera frame", "cloud_frame: opengl", "under 'sensor:'"]
    absent: ["ok: the dataset is valid"]
  - name: cloud_opengl_declared
    what: clouds in OpenGL's camera frame declared sensor.cloud_frame opengl are converted and calibrate
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - transform_cloud: {capture: all, matrix: [[1, 0, 0], [0, -1, 0], [0, 0, -1]]}
      - cloud_frame: opengl
    command: calibrate
    exit: 0
    words: ["PASS", "63/63 markers"]
    absent: ["left-handed", "camera frame", "z < 0"]
  - name: cloud_in_robot_frame
    what: clouds already moved into the gantry's base frame by the sensor's software (was called a unit error)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - transform_cloud: {capture: all, matrix: [[1, 0, 0], [0, -1, 0], [0, 0, -1]], by: [270, 370, 347]}
    command: calibrate
    exit: 2
    words: ["do not lie on the rays of the grid's pixels", "transformed into another frame", "export it in the sensor's own frame"]
    absent: ["cloud_units", "PASS"]
  - name: cloud_turned_180
    what: every cloud turned 180 deg about the optical axis (right-handed; the calibration is of that frame)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - transform_cloud: {capture: all, matrix: [[-1, 0, 0], [0, -1, 0], [0, 0, 1]]}
    command: calibrate
    exit: 0
    words: ["turned by 180 deg about the optical axis", "the calibration is of this frame", "PASS"]
  - name: fixed_sensor_cloud_x_mirrored
    what: a fixed sensor whose clouds have x mirrored (was PASS, 179 deg and 792 mm off, sigma 0.03 deg)
    simulate: --mounting eye_to_hand --views 3 --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contacts 5 --checks 12
    mutate:
      - transform_cloud: {capture: all, matrix: [[-1, 0, 0], [0, 1, 0], [0, 0, 1]]}
    command: calibrate
    exit: 2
    words: ["the cloud's frame is left-handed", "x decreases along the image's columns", "negate x in every point"]
    absent: ["PASS"]
  - name: sensor_short_corrected
    what: a sensor measuring 0.5 % short, with a Z move (the robot is the ruler)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 71 --checks 12 --depth-scale 0.995 --move 60,0,0 --move 0,60,0 --move 0,0,-40
    command: calibrate
    exit: 0
    words: ["warning: the sensor measures 0.5", "% short against the robot's moves", "corrected"]
    absent: ["printed at", "left out"]
  - name: sensor_short_fixed
    what: the same sensor with the rigid model asked for (solve.sensor_scale=fixed)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 71 --checks 12 --depth-scale 0.995 --move 60,0,0 --move 0,60,0 --move 0,0,-40
    command: calibrate
    args: ["--set", "solve.sensor_scale=fixed"]
    exit: 1
    words: ["the sensor measures 0.5", "with solve.sensor_scale=fixed the rigid model does not fit", "solve.sensor_scale=auto"]
    absent: ["too short"]
  - name: sensor_short_uniform_seed_12
    what: the same 0.5 % short sensor (uniform, the same in every direction), another seed
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --depth-scale 0.995 --move 60,0,0 --move 0,60,0 --move 0,0,-40
    command: calibrate
    exit: 0
    words: ["warning: the sensor measures 0.", "% short", "corrected"]
    absent: ["differs by direction", "left out"]
  - name: range_map_read_as_z
    what: depth maps that hold the distance along each ray, declared as z (was "board not found")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --format depth_png --depth-kind range
    mutate:
      - depth_kind: z
    command: calibrate
    exit: 2
    words: ["capture 'origin'", "the board reads curved", "holds the distance along each ray (range), not z", "set sensor: depth_kind: range"]
  - name: z_map_declared_range
    what: depth maps that hold z, declared as range
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --format depth_png
    mutate:
      - depth_kind: range
    command: calibrate
    exit: 2
    words: ["the board reads curved", "the depth map holds z, not range", "depth_kind"]
  - name: board_seen_without_depth
    what: one capture whose board is in the image but has no depth at all (was "no planar region ... raise setDistanceThresholdMm")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - no_depth: {capture: x}
    command: calibrate
    exit: 1
    words: ["capture 'x'", "the board was found in the image (63 markers)", "100 % of its area has no depth", "check that the sensor returns depth on the board"]
    absent: ["setDistanceThresholdMm", "not found"]

  # ---------------------------------------------------------------- duplicates
  - name: same_cloud_two_ids
    what: the same cloud file listed twice, as captures x and x2 (was accepted, the sigma shrinking)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - duplicate_capture: {of: x, as: x2}
    command: calibrate
    exit: 2
    words: ["'captures[3].cloud'", "the same file as capture 'x'", "list each capture once"]
  - name: copied_capture
    what: capture x's cloud copied to another file and listed as x2 at another robot position
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - copy_capture: {of: x, as: x2, robot_by: [0, 0, 20]}
    command: calibrate
    exit: 2
    words: ["captures 'x' and 'x2' hold the same data", "list each stop of the robot once"]
  - name: contact_twice
    what: contacts[0] listed a second time (was "5 of 5 agree")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - duplicate_contact: 0
    command: calibrate
    exit: 2
    words: ["'contacts[4].marker'", "is already contacts[0]", "touch another marker"]
  - name: check_twice
    what: checks[0] listed a second time
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - duplicate_check: 0
    command: calibrate
    exit: 2
    words: ["'checks[12].marker'", "is already checks[0]", "touch another marker"]

  # ---------------------------------------------------------------- outputs and batch
  - name: failed_run_after_success
    what: a failing run (the only contact's index wrong) into an --out holding a successful run's outputs (was the old report.html left beside the new report.json)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contact 3,4 --checks 12
    mutate:
      - contact_marker: {index: 0, to: [3, 5]}
    command: calibrate
    out: after_success
    exit: 1
    words: ["the checks disagree with the calibration", "calibration.yaml was not written"]
  - name: path_not_utf8
    what: a failing run in a folder whose name is not UTF-8 (was json.exception.type_error.316, no report.json at all)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contact 3,4 --checks 12
    mutate:
      - contact_marker: {index: 0, to: [3, 5]}
    command: calibrate
    folder_suffix_hex: ff
    exit: 1
    words: ["the checks disagree with the calibration", "report.json and report.html (\"ok\": false)"]
    absent: ["type_error", "internal error"]
  - name: batch_counts_check_failure
    what: batch over a good dataset and one whose checks are 15 mm off (the only contact's index wrong) (was counted as ok)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contact 3,4 --checks 12
    mutate:
      - contact_marker: {index: 0, to: [3, 5]}
    command: batch
    exit: 1
    words: ["] FAIL", "1 passed, 1 failed", "the checks disagree with the calibration"]

  # ---------------------------------------------------------------- a fixed sensor (mounting: eye_to_hand)
  - name: fixed_sensor_contact_wrong_index_of_5
    what: a fixed sensor, 3 views; contacts[3] written [6, 7] for the [6, 8] touched, among 5 contacts (the other 4 determine base_T_sensor)
    simulate: --mounting eye_to_hand --views 3 --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contacts 5 --checks 12
    mutate:
      - contact_marker: {index: 3, to: [6, 7]}
    command: calibrate
    exit: 0
    words: ["contacts: 4 of 5 agree", "warning: contacts[3] (marker [6, 7]) is 14.", "mm from where the other touched markers put it", "a bad touch or a wrong marker index", "it is left out", "warning: contacts[3] was touched 0.", "mm from where marker [6, 8] is, not [6, 7]: write [6, 8]", "verdict: pass"]
    absent: ["5 of 5 agree", "contacts[0] (marker", "contacts[1] (marker", "contacts[2] (marker", "contacts[4] (marker"]
  - name: fixed_sensor_check_wrong_index
    what: a fixed sensor, 3 views; checks[1] written [0, 6] for the [0, 7] touched, among 12 checks
    simulate: --mounting eye_to_hand --views 3 --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contacts 5 --checks 12
    mutate:
      - check_marker: {index: 1, to: [0, 6]}
    command: calibrate
    exit: 1
    words: ["checks[1] (marker [0, 6])", "those checks are wrong, not the calibration", "checks[1] was touched 0.", "mm from where marker [0, 7] is, not [0, 6]: write [0, 7]"]
  - name: fixed_sensor_contacts_on_one_row
    what: "a fixed sensor; the 3 contacts all on row 0 ([0, 0], [0, 4], [0, 8]): the rotation about that row is not determined"
    simulate: --mounting eye_to_hand --views 3 --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contact 0,0 --contact 0,4 --contact 0,8 --checks 12
    command: calibrate
    exit: 1
    words: ["contacts[0] (marker [0, 0]), contacts[1] (marker [0, 4]), contacts[2] (marker [0, 8])", "nearly on one line", "rotation about that line is not determined", "touch also marker [6, ", "and marker [6, ", "far from that line"]
    absent: ["left out"]
  - name: fixed_sensor_contacts_on_one_row_of_4
    what: "a fixed sensor; 4 contacts all on the middle row 3: the markers to touch instead lie on both sides of it"
    simulate: --mounting eye_to_hand --views 3 --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contact 3,0 --contact 3,3 --contact 3,5 --contact 3,8 --checks 12
    command: calibrate
    exit: 1
    words: ["contacts[3] (marker [3, 8])", "nearly on one line", "rotation about that line is not determined", "touch also marker [0, ", "and marker [6, ", "far from that line"]
    absent: ["left out", "no 3 of them agree"]
  - name: fixed_sensor_contacts_in_metres
    what: a fixed sensor; every contact in metres, the checks in mm
    simulate: --mounting eye_to_hand --views 3 --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contacts 5 --checks 12
    mutate:
      - contacts_scale: 0.001
    command: calibrate
    exit: 2
    words: ["'contacts'", "the contacts look like metres", "multiply by 1000"]
    absent: ["on one line", "disagree"]
  - name: fixed_sensor_robot_left_in_capture
    what: a fixed sensor; a robot position left in capture view2 (an eye_in_hand dataset.yaml edited by hand)
    simulate: --mounting eye_to_hand --views 3 --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contacts 5 --checks 12
    mutate:
      - capture_robot: {capture: view2, robot: [270, 370, 347]}
    command: calibrate
    exit: 2
    words: ["'captures[1].robot'", "mounting: eye_to_hand has no robot positions", "remove 'robot'", "mounting: eye_in_hand"]
  - name: fixed_sensor_board_moved_before_view3
    what: a fixed sensor; the board pushed 2 mm (sensor x) before the last of 3 views
    simulate: --mounting eye_to_hand --views 3 --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contacts 5 --checks 12
    mutate:
      - shift_capture: {capture: view3, by: [2, 0, 0]}
    command: calibrate
    exit: 1
    words: ["capture 'view3' (1.15", "mm rms per axis", "sees the board elsewhere than the other captures", "remove that capture"]
    absent: ["capture 'view1' (", "capture 'view2' (", "in different places"]
  - name: fixed_sensor_board_moved_of_2_views
    what: a fixed sensor, 2 views, the board pushed 2 mm (sensor x) before the second (which one moved cannot be told; was "0.577 mm RMS per axis apart", half their distance)
    simulate: --mounting eye_to_hand --views 2 --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contacts 5 --checks 12
    mutate:
      - shift_capture: {capture: view2, by: [2, 0, 0]}
    command: calibrate
    exit: 1
    words: ["the captures see the board in different places", "up to 1.15", "mm rms per axis apart", "capture again"]
  # Issue 25: the robot's frame (and the touches') against the sensor's.
  - name: robot_z_down_moves_xyz
    what: a gantry whose Z counts downwards (Z negated in robot positions and touches), moves x, y, z (was "robot positions of 'x' and 'y' look swapped")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --move 60,0,0 --move 0,45,0 --move 0,0,40
    mutate:
      - robot_frame: {axes: [x, y, -z]}
    command: calibrate
    exit: 2
    words: ["mirror image of what the sensor saw", "left-handed", "z axis counts downwards", "robot_axes: [x, y, -z]"]
    absent: ["look swapped", "PASS"]
  - name: robot_y_inverted_moves_xyz
    what: one robot axis inverted (Y negated everywhere), moves x, y, z
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --move 60,0,0 --move 0,45,0 --move 0,0,40
    mutate:
      - robot_frame: {axes: [x, -y, z]}
    command: calibrate
    exit: 2
    words: ["mirror image of what the sensor saw", "x or y axis counts the other way", "robot_axes: [x, -y, z]"]
    absent: ["look swapped", "PASS"]
  - name: robot_z_down_moves_xy
    what: a gantry whose Z counts downwards, moves x, y only (was PASS, 687 mm off along z, sigma 0.016 mm)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - robot_frame: {axes: [x, y, -z]}
    command: calibrate
    exit: 2
    words: ["mm behind the board", "z axis counts downwards", "robot_axes: [x, y, -z]"]
    absent: ["PASS"]
  - name: robot_y_inverted_moves_xy
    what: one robot axis inverted (Y negated everywhere), moves x, y only (was PASS, 180 deg and 904 mm off, sigma 0.02 deg)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - robot_frame: {axes: [x, -y, z]}
    command: calibrate
    exit: 2
    words: ["mm behind the board", "x or y axis counts the other way", "robot_axes: [x, -y, z]"]
    absent: ["PASS"]
  - name: robot_x_y_exchanged_moves_xy
    what: a controller whose X and Y are exchanged (a left-handed frame), moves x, y only
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - robot_frame: {axes: [y, x, z]}
    command: calibrate
    exit: 2
    words: ["mm behind the board", "mirrored against the sensor's camera frame", "robot_axes"]
    absent: ["PASS"]
  - name: robot_z_down_declared
    what: a gantry whose Z counts downwards, declared with robot_axes [x, y, -z]; moves x, y, z
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --move 60,0,0 --move 0,45,0 --move 0,0,40
    mutate:
      - robot_frame: {axes: [x, y, -z]}
      - robot_axes: [x, y, -z]
    command: calibrate
    exit: 0
    words: ["verdict: PASS"]
    absent: ["mirror", "counts downwards"]
  - name: robot_z_down_declared_moves_xy
    what: a gantry whose Z counts downwards, declared with robot_axes [x, y, -z]; moves x, y only
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - robot_frame: {axes: [x, y, -z]}
      - robot_axes: [x, y, -z]
    command: calibrate
    exit: 0
    words: ["verdict: PASS"]
    absent: ["behind the board"]
  - name: after_c_robot_z_down_moves_xy
    what: a sensor after C on a gantry whose Z counts downwards, moves x, y only at each C angle (was PASS, tool_T_sensor 688 mm off along z)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --pattern charuco --c-axis after_c
    mutate:
      - robot_frame: {axes: [x, y, -z]}
    command: calibrate
    exit: 2
    words: ["mm behind the board", "z axis counts downwards", "robot_axes: [x, y, -z]", "code: mirrored_frame"]
    absent: ["PASS"]
  - name: after_c_robot_z_down_declared
    what: the same sensor after C with Z counting downwards declared by robot_axes [x, y, -z]
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --pattern charuco --c-axis after_c
    mutate:
      - robot_frame: {axes: [x, y, -z]}
      - robot_axes: [x, y, -z]
    command: calibrate
    exit: 0
    words: ["verdict: PASS", "from the TCP being on the sensor's side of the board at every capture, each at its C angle"]
    absent: ["behind the board"]
  - name: robot_axes_misdeclared
    what: robot_axes [x, y, -z] declared for a controller whose Z counts upwards, moves x, y only
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - robot_axes: [x, y, -z]
    command: calibrate
    exit: 2
    words: ["mm behind the board", "mirrored against the sensor's camera frame"]
    absent: ["PASS"]
  - name: robot_axes_invalid
    what: robot_axes naming one axis twice
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - robot_axes: [x, x, -z]
    command: validate
    exit: 2
    words: ["robot_axes", "named twice", "name each of x, y and z once"]
  - name: touches_in_user_frame_turned_180
    what: touches recorded in a user frame turned 180 deg about Z, robot positions in base (was "renumber them", which then passes 458 mm off)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - transform_touches: {matrix: [[-1, 0, 0], [0, -1, 0], [0, 0, 1]], by: [200, 300, 0]}
    command: calibrate
    exit: 1
    words: ["turned 180 deg", "a frame turned 180 deg about z against the robot positions'", "record every position in one frame", "renumbered, the sensor's origin would sit at", "renumbering would give a wrong calibration"]
    absent: ["PASS"]
  - name: fixed_sensor_touches_y_inverted
    what: a fixed sensor, touches with Y negated (a left-handed touch frame; was PASS, 179 deg off)
    simulate: --mounting eye_to_hand --views 3 --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contacts 5 --checks 12
    mutate:
      - robot_frame: {axes: [x, -y, z]}
    command: calibrate
    exit: 2
    words: ["under the touched board, looking up at it", "x or y axis counts the other way", "robot_axes: [x, -y, z]"]
    absent: ["PASS"]
  - name: fixed_sensor_touches_z_down
    what: a fixed sensor, touches with Z negated (was PASS, 8 mm off at 400 sigma; touches on one plane cannot show it)
    simulate: --mounting eye_to_hand --views 3 --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contacts 5 --checks 12
    mutate:
      - robot_frame: {axes: [x, y, -z]}
    command: calibrate
    exit: 0
    words: ["cannot show a robot z that counts downwards", "robot_axes: [x, y, z]", "[x, y, -z]"]
  - name: fixed_sensor_touches_z_down_declared
    what: a fixed sensor, touches with Z negated and declared with robot_axes [x, y, -z]
    simulate: --mounting eye_to_hand --views 3 --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contacts 5 --checks 12
    mutate:
      - robot_frame: {axes: [x, y, -z]}
      - robot_axes: [x, y, -z]
    command: calibrate
    exit: 0
    words: ["verdict: PASS"]
    absent: ["cannot show a robot z"]
  - name: image_shifted_8_px
    what: the image registered 8 px off the cloud (was PASS, 2.0 mm off at 19 sigma)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - image_file: {capture: origin, shift: [8, 0]}
      - image_file: {capture: x, shift: [8, 0]}
      - image_file: {capture: y, shift: [8, 0]}
    command: calibrate
    exit: 2
    words: ["image_origin.png", "px off the cloud's own rgb", "give the image taken with this cloud", "load.verify_image=false"]
    absent: ["PASS"]
  - name: image_mirrored
    what: one capture's image mirrored left-right against its cloud
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - image_file: {capture: x, flip: lr}
    command: validate
    exit: 2
    words: ["image_x.png", "mirrored left-right against the cloud's own rgb", "flip or rotate setting"]
  - name: image_of_another_capture
    what: capture 'y' given the image of capture 'x'
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - image_file: {capture: y, from: x}
    command: calibrate
    exit: 2
    words: ["image_y.png", "an image of another capture", "give the image taken with this cloud"]
    absent: ["PASS"]
  - name: image_aligned_given
    what: every capture given its own image as a file (the same pixels as the cloud's colour)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - image_file: {capture: origin}
      - image_file: {capture: x}
      - image_file: {capture: y}
    command: calibrate
    exit: 0
    words: ["verdict: PASS"]
    absent: ["px off", "mirrored"]
  - name: checks_as_offsets_from_contact
    what: every check written as its offset from contacts[0] (was told the calibration is wrong and to check the contacts marker indices)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - checks_relative_to_contact: 0
    command: calibrate
    exit: 1
    words: ["the checks agree with the calibration once contacts[0] is added to each", "written as offsets from contacts[0]", "as the tcp position the controller showed"]
    absent: ["the calibration is wrong", "marker indices"]
  - name: checks_in_user_frame_turned
    what: the checks recorded in a user frame turned 90 deg about Z, contacts and robot positions in base
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - transform_touches: {which: checks, matrix: [[0, -1, 0], [1, 0, 0], [0, 0, 1]], by: [500, -100, 0]}
    command: calibrate
    exit: 1
    words: ["the checks agree with the calibration once turned 90.0 deg", "recorded in another frame than the robot positions and contacts", "record them in the frame of the robot positions"]
    absent: ["the calibration is wrong"]
  - name: fixed_sensor_checks_as_offsets_from_contact
    what: a fixed sensor, every check written as its offset from contacts[1]
    simulate: --mounting eye_to_hand --views 3 --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contacts 5 --checks 12
    mutate:
      - checks_relative_to_contact: 1
    command: calibrate
    exit: 1
    words: ["once contacts[1] is added to each", "written as offsets from contacts[1]"]
    absent: ["the calibration is wrong"]
  - name: one_contact_touched_3mm_off
    what: the only contact touched 3 mm off its marker, 12 checks (the checks all move by one vector, which is not another frame)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contact 3,4 --checks 12 --contact-offset '#1:0,3,0'
    command: calibrate
    exit: 1
    words: ["the checks disagree with the calibration", "check the contacts"]
    absent: ["another frame", "offsets from", "a mistyped number (the decimal", "read the contact's position off the controller again"]
  # Issue 26: every refusal names the cause and an action that can work.
  - name: robot_in_inches
    what: every robot position in inches (was "25.406 times as far ... check the units of the clouds and of the robot positions")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - robot_scale: 0.0393700787
    command: calibrate
    exit: 2
    words: ["the robot positions look like inches", "multiply every captures[].robot by 25.4"]
    absent: ["cloud_units"]
  - name: robot_in_centimetres
    what: every robot position in centimetres
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - robot_scale: 0.1
    command: calibrate
    exit: 2
    words: ["the robot positions look like centimetres", "multiply every captures[].robot by 10"]
  - name: robot_in_metres
    what: every robot position in metres
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - robot_scale: 0.001
    command: calibrate
    exit: 2
    words: ["1000", "the robot positions are in metres", "give them in mm"]
  - name: robot_typo_tenfold
    what: one robot value typed 3300 for 330, 3 captures (was "0.023 times as far ... check units", no capture named)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - robot_offset: {capture: x, by: [2970, 0, 0]}
    command: calibrate
    exit: 1
    words: ["capture 'x'", "the robot says 3030.00 mm", "the robot position of capture 'x' is off by about 2969", "check its robot position"]
    absent: ["units", "times as far"]
  - name: robot_typo_tenfold_of_6
    what: one robot value typed ten times too large among 6 captures
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --move 60,0,0 --move 0,60,0 --move 0,0,-40 --move -60,0,0 --move 0,-60,0
    mutate:
      - robot_offset: {capture: z_neg, by: [0, 0, 2763]}
    command: calibrate
    exit: 0
    words: ["the robot position of capture 'z_neg' is off by about 2762", "left out"]
  - name: robot_position_typed_twice
    what: capture y given capture x's robot position (was "the robot did not move ... add captures moved at least 28859 mm")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - robot_copy: {from: x, to: y}
    command: calibrate
    exit: 1
    words: ["capture 'x' and capture 'y' have the same robot position", "84.8", "was given the other's robot position"]
    absent: ["add captures moved", "did not move"]
  - name: robot_typo_1mm_of_3
    what: capture x's robot X typed 1 mm off, 3 captures (was "moves too short ... add a capture moved 349 mm")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - robot_offset: {capture: x, by: [1, 0, 0]}
    command: calibrate
    exit: 1
    words: ["far above a gantry's usual 0.01-0.05 mm", "the data disagree with themselves", "capture 'x' fits worst", "check its robot position", "longer moves are not the answer"]
    absent: ["add a capture moved"]
  - name: board_nudged_of_3
    what: the board pushed 2 mm (sensor y) before capture y, 3 captures (was "add a capture moved 543 mm along base Y")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - shift_capture: {capture: y, by: [0, 2, 0]}
    command: calibrate
    exit: 1
    words: ["capture 'y'", "the board moved", "off by about 2.0", "that the board is fixed to the table"]
    absent: ["add a capture moved"]
  - name: head_turned_of_3
    what: the head turned 2 deg about the sensor's axis in capture y, 3 captures (was "moves too short ... add a capture moved 150 mm")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - transform_cloud: {capture: y, matrix: [[0.99939083, -0.0348995, 0], [0.0348995, 0.99939083, 0], [0, 0, 1]]}
    command: calibrate
    exit: 1
    words: ["capture 'y' sees the board turned 2.00 deg about the sensor's optical axis", "a gantry's head only translates", "capture it again"]
    absent: ["add a capture moved"]
  - name: depth_units_tenfold
    what: 16-bit depth maps of 0.1 mm declared depth_units 1 (was "set board.spacing 150.00", then "contacts look like centimetres")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --format depth_png
    mutate:
      - sensor_set: {path: depth_units, value: 1}
    command: calibrate
    exit: 2
    words: ["the sensor's lengths are off, not the board", "sensor.depth_units", "0.1 would fit", "keep board.spacing: 15"]
    absent: ["set board.spacing: 150"]
  - name: depth_fx_ten_percent_off
    what: the depth maps' fx given 10 % too large (was "set board.spacing 16.67")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --format depth_png
    mutate:
      - sensor_set: {path: intrinsics.fx, value: 584.4}
    command: calibrate
    exit: 2
    words: ["0.909 times its size along the sensor's x", "the focal lengths of sensor.intrinsics are off", "fx: 531.3"]
    absent: ["set board.spacing", "robot position"]
  - name: depth_intrinsics_twice_resolution
    what: the depth maps given the intrinsics of twice their resolution (was "set board.spacing 7.60", then "0.555 times as far")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --format depth_png
    mutate:
      - sensor_set: {path: intrinsics.fx, value: 1062.5}
      - sensor_set: {path: intrinsics.fy, value: 1062.5}
      - sensor_set: {path: intrinsics.cx, value: 399}
      - sensor_set: {path: intrinsics.cy, value: 319}
    command: calibrate
    exit: 2
    words: ["near the far corner of this 400 x 320 depth map", "the intrinsics of a 800 x 640 image", "times 0.5"]
    absent: ["set board.spacing"]
  - name: depth_focal_lengths_doubled
    what: the depth maps' fx and fy doubled, cx and cy right (the grid half its size across the view)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --format depth_png
    mutate:
      - sensor_set: {path: intrinsics.fx, value: 1062.5}
      - sensor_set: {path: intrinsics.fy, value: 1062.5}
    command: calibrate
    exit: 2
    words: ["the sensor's lengths are off, not the board", "the focal lengths fx, fy of sensor.intrinsics", "keep board.spacing: 15"]
    absent: ["set board.spacing: 7"]
  - name: depth_cx_off_with_z_moves
    what: the depth maps' cx 20 px off (219.5 for 199.5), five captures with two moves along Z (was "no single capture explains it")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --format depth_png --move 60,0,0 --move 0,60,0 --move 0,0,40 --move 30,30,80
    mutate:
      - sensor_set: {path: intrinsics.cx, value: 219.5}
    command: calibrate
    exit: 2
    words: ["the sensor's points shear with depth", "principal point off", "These data fit sensor.intrinsics cx: 199.", "(for 219.5)", "the calibration succeeds"]
    absent: ["check the robot positions of every capture", "cy: "]
  - name: depth_cx_off_corrected
    what: "the depth maps' cx 10 px off, five captures with two moves along Z: solved with a direction-dependent correction (was named principal stretches only)"
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --format depth_png --move 60,0,0 --move 0,60,0 --move 0,0,40 --move 30,30,80
    mutate:
      - sensor_set: {path: intrinsics.cx, value: 209.5}
    command: calibrate
    exit: 0
    words: ["that stretch is a shear with depth", "sensor.intrinsics cx: 199.", "(for 209.5)", "PASS"]
    absent: ["principal stretches", "cy: "]
  - name: depth_cy_off_one_z_move
    what: the depth maps' cy 16 px off, four captures with one move along Z (was "the robot's positions scatter", a mistyped robot position first)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --format depth_png --move 60,0,0 --move 0,60,0 --move 0,0,40
    mutate:
      - sensor_set: {path: intrinsics.cy, value: 143.5}
    command: calibrate
    exit: 1
    words: ["Likely, in order: the sensor's points shear with depth", "a mistyped robot position fits as well", "sensor.intrinsics cy: 159.", "would fit"]
    absent: ["cx: "]
  - name: after_c_depth_cx_off_with_z_moves
    what: a sensor after C, the depth maps' cx 10 px off, two moves along Z at C = 0 (was "capture 'm4' disagrees, its robot position 1.06 mm off", named alone)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --pattern charuco --c-axis after_c --format depth_png --move 60,0,0 --move 0,60,0 --move 0,0,40 --move 30,30,80
    mutate:
      - sensor_set: {path: intrinsics.cx, value: 209.5}
    command: calibrate
    exit: 2
    words: ["at c = 0.00 deg the captures moved in 3 directions show that the sensor's points shear with depth", "one capture stands out instead", "These data fit sensor.intrinsics cx: 199.", "(for 209.5)", "the calibration succeeds", "code: depth_intrinsics"]
    absent: ["PASS", "code: inconsistent_moves"]
  - name: depth_cx_off_moves_in_one_plane
    what: the depth maps' cx 20 px off with moves along X and Y only (was "add a capture moved 54 mm along base X", which would calibrate on the shear)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --format depth_png
    mutate:
      - sensor_set: {path: intrinsics.cx, value: 219.5}
    command: calibrate
    exit: 1
    words: ["is above a gantry's usual 0.01-0.05 mm", "a sensor whose points shear with depth", "add two captures moved along Z by different lengths"]
  - name: depth_fx_three_percent_off
    what: the depth maps' fx 3 % too large (was "the robot's positions scatter 0.76 mm", a mistyped robot position first)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --format depth_png
    mutate:
      - sensor_set: {path: intrinsics.fx, value: 547.2}
    command: calibrate
    exit: 2
    words: ["0.971 times its size along the sensor's x", "These data fit fx: 531.", "(for 547.2)", "the calibration succeeds"]
    absent: ["check its robot position", "fy: "]
  - name: depth_fy_five_percent_off
    what: the depth maps' fy 5 % too small (was "the robot position of capture 'y' is off by about 2.8 mm")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --format depth_png
    mutate:
      - sensor_set: {path: intrinsics.fy, value: 504.7}
    command: calibrate
    exit: 2
    words: ["times along its y", "the focal length fy of sensor.intrinsics looks off", "These data fit fy: 531.", "(for 504.7)"]
    absent: ["check its robot position"]
  - name: fixed_sensor_depth_units_tenfold
    what: "a fixed sensor's 16-bit depth maps of 0.1 mm declared depth_units 1 (was set board.spacing 150.00, no robot moves to tell)"
    simulate: --mounting eye_to_hand --views 3 --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contacts 5 --checks 12 --format depth_png
    mutate:
      - sensor_set: {path: depth_units, value: 1}
    command: calibrate
    exit: 2
    words: ["the sensor's lengths are off, not the board", "where the TCP touched them", "sensor.depth_units", "0.1 would fit", "keep board.spacing: 15"]
    absent: ["set board.spacing: 150"]
  - name: fixed_sensor_spacing_wrong
    what: a fixed sensor's board declared at 12 mm for 15 (the touches agree with the clouds)
    simulate: --mounting eye_to_hand --views 3 --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contacts 5 --checks 12 --format depth_png
    mutate:
      - board_spacing: 12
    command: calibrate
    exit: 2
    words: ["set board.spacing: 15.0", "the touches agree"]
    absent: ["depth_units", "the sensor's lengths are off"]
  - name: second_yaml_document
    what: a second YAML document (a '---' and more keys) appended to dataset.yaml (was silently ignored)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - append_text: "---\ncaptures: []\n"
    command: validate
    exit: 2
    words: ["a second yaml document starts here", "one document per file"]
  - name: head_turned_of_6
    what: the head turned 2 deg about the sensor's axis in capture y, 6 captures (the other 5 give the answer)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --move 60,0,0 --move 0,60,0 --move 0,0,-40 --move -60,0,0 --move 0,-60,0
    mutate:
      - transform_cloud: {capture: y, matrix: [[0.99939083, -0.0348995, 0], [0.0348995, 0.99939083, 0], [0, 0, 1]]}
    command: calibrate
    exit: 0
    words: ["capture 'y' sees the board turned 2.00 deg", "left out"]
  - name: moves_short_within_view
    what: moves of 15 mm, too short for the rotation; the move suggested keeps the board in view (the view measured from the first capture)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --move 15,0,0 --move 0,15,0
    command: calibrate
    exit: 1
    words: ["too short for the measured noise", "add a capture moved 31 mm along base x"]
    absent: ["the board stays in view for about"]
  - name: depth_fx_absurd
    what: the depth maps' fx typed 1e300 (was "0 of 63 markers usable ... ray_misses_plane", board_without_depth)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --format depth_png
    mutate:
      - sensor_set: {path: intrinsics.fx, value: 1e300}
    command: calibrate
    exit: 2
    words: ["sensor.intrinsics.fx", "beyond any sensor's focal length", "check the value"]
    absent: ["markers usable", "ray_misses_plane"]
  - name: depth_units_absurd
    what: the depth maps' depth_units typed 1e300 (was "all 128000 depth values are holes")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --format depth_png
    mutate:
      - sensor_set: {path: depth_units, value: 1e300}
    command: calibrate
    exit: 2
    words: ["sensor.depth_units", "outside any depth map's units", "check the value"]
    absent: ["holes"]
  - name: board_spacing_absurd
    what: board.spacing typed 1e300 (was exit 0, the board's scale not judged)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - board_spacing: 1e300
    command: calibrate
    exit: 2
    words: ["board.spacing", "beyond any printed board's lengths", "check the value"]
  - name: contact_value_decimal_of_4
    what: one contact's x typed with the decimal point one place off, 4 contacts (the other 3 give the answer)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - touch_value: {which: contacts, index: 0, axis: 0, times: 10}
    command: calibrate
    exit: 0
    words: ["contacts[0] (dataset.yaml:", "its x reads", "a mistyped number (the decimal point is off)", "left out"]
  - name: check_value_decimal
    what: one check's y typed with the decimal point one place off (was "a wrong marker index or a bad touch" only)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - touch_value: {which: checks, index: 0, axis: 1, times: 0.1}
    command: calibrate
    exit: 1
    words: ["checks[0] (dataset.yaml:", "its y reads", "a mistyped number (the decimal point is off)", "read the check's position off the controller again"]
  - name: check_value_3mm
    what: one check's z typed 3 mm off
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12
    mutate:
      - touch_value: {which: checks, index: 2, axis: 2, plus: 3}
    command: calibrate
    exit: 1
    words: ["checks[2] (dataset.yaml:", "its z reads", "mm along z alone", "a mistyped number, or the tip touched beside (or above) the marker"]
    absent: ["decimal point"]
  - name: lone_contact_value_decimal
    what: the only contact's y typed with the decimal point one place off, 12 checks (was "the checks ... were written in another frame")
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --contact 3,4 --checks 12
    mutate:
      - touch_value: {which: contacts, index: 0, axis: 1, times: 10}
    command: calibrate
    exit: 1
    words: ["the checks agree with each other and are all off by", "rests on contacts[0] alone", "its y reads", "a mistyped number"]
    absent: ["another frame"]
  - name: moves_collinear_z_down
    what: collinear moves on a controller whose Z counts downwards, declared (the move to add was given in base's numbers)
    simulate: --preset demo --width 400 --height 320 --clutter 0 --seed 12 --checks 12 --move 60,0,0 --move 120,0,0
    mutate:
      - robot_frame: {axes: [x, y, -z]}
      - robot_axes: [x, y, -z]
    command: calibrate
    exit: 1
    words: ["the robot moves are collinear", "along the controller's +y (base y)", "robot [270.0, 490.0, -347.0] in the controller's axes [x, y, -z]"]
    absent: ["(robot [270.0, 490.0, 347.0])"]
