# The bad-input corpus of issue 7 ("Hardening"): what gantrycal must answer to broken input.
# Format and fields: README.md in this folder. Run by test/pipeline/test_bad_inputs.cpp
# (test_pipeline "[bad]").
format: gantrycal-bad-inputs/1
cases:
  # ---------------------------------------------------------------- files (static, 8 x 6 clouds)
  - name: file_missing
    what: capture 'x' names a cloud that does not exist
    command: validate
    input: datasets/file_missing.yaml
    exit: 2
    words: ["capture 'x'", "does_not_exist.pcd", "not found", "check the path"]
  - name: file_empty
    what: capture 'x' is a 0-byte file
    command: validate
    input: datasets/file_empty.yaml
    exit: 2
    words: ["capture 'x'", "empty.pcd", "is empty (0 bytes)"]
  - name: file_not_a_pcd
    what: capture 'x' is the start of a PNG file named .pcd
    command: validate
    input: datasets/file_not_a_pcd.yaml
    exit: 2
    words: ["capture 'x'", "not_a_pcd.pcd", "not a PCD file"]
  - name: file_text
    what: capture 'x' is a text file
    command: validate
    input: datasets/file_text.yaml
    exit: 2
    words: ["capture 'x'", "text.pcd", "not a PCD file"]
  - name: file_truncated_binary
    what: a DATA binary cloud cut in half
    command: validate
    input: datasets/file_truncated_binary.yaml
    exit: 2
    words: ["capture 'x'", "truncated_binary.pcd", "truncated", "768 bytes", "copy the capture again"]
  - name: file_truncated_binary_calibrate
    what: the same cut file given to calibrate
    command: calibrate
    input: datasets/file_truncated_binary.yaml
    exit: 2
    words: ["capture 'x'", "truncated_binary.pcd", "truncated"]
  - name: file_truncated_compressed
    what: a DATA binary_compressed cloud missing its last 40 bytes
    command: validate
    input: datasets/file_truncated_compressed.yaml
    exit: 2
    words: ["capture 'x'", "truncated_compressed.pcd", "truncated", "compressed block"]
  - name: file_size_count
    what: 4 FIELDS but 3 SIZE entries
    command: validate
    input: datasets/file_size_count.yaml
    exit: 2
    words: ["capture 'x'", "size_count.pcd", "FIELDS has 4 entries but SIZE has 3", "must agree", "copy the capture again"]
  - name: file_count_count
    what: 4 FIELDS but 3 COUNT entries
    command: validate
    input: datasets/file_count_count.yaml
    exit: 2
    words: ["capture 'x'", "count_count.pcd", "FIELDS has 4", "COUNT 3", "must agree", "copy the capture again"]
  - name: file_type_unknown
    what: TYPE Q for the intensity field
    command: validate
    input: datasets/file_type_unknown.yaml
    exit: 2
    words: ["capture 'x'", "type_unknown.pcd", "'intensity' has TYPE Q", "expected I, U or F", "export it again"]
  - name: file_size_float3
    what: a float field of 3 bytes (SIZE and TYPE disagree)
    command: validate
    input: datasets/file_size_float3.yaml
    exit: 2
    words: ["capture 'x'", "size_float3.pcd", "'intensity' has SIZE 3", "copy the capture again"]
  - name: file_points_mismatch
    what: WIDTH 8 x HEIGHT 6 but POINTS 40
    command: validate
    input: datasets/file_points_mismatch.yaml
    exit: 2
    words: ["capture 'x'", "points_mismatch.pcd", "(8 x 6 = 48) does not match POINTS 40", "copy the capture again"]
  - name: file_gigabytes
    what: a binary header claiming 400000 x 300000 points (1.9 TB) over 768 bytes of data
    command: validate
    input: datasets/file_gigabytes.yaml
    exit: 2
    words: ["capture 'x'", "gigabytes.pcd", "truncated, or its header is corrupt", "120000000000 points", "copy the capture again"]
  - name: file_gigabytes_compressed
    what: a binary_compressed header claiming 400000 x 300000 points
    command: validate
    input: datasets/file_gigabytes_compressed.yaml
    exit: 2
    words: ["capture 'x'", "gigabytes_compressed.pcd", "corrupt", "unpacks to 768 bytes", "copy the capture again"]
  - name: file_height1
    what: an unorganized cloud (WIDTH 48, HEIGHT 1)
    command: validate
    input: datasets/file_height1.yaml
    exit: 2
    words: ["capture 'x'", "height1.pcd", "not organized (HEIGHT 1)", "export the capture organized"]
  - name: file_height1_calibrate
    what: the same unorganized cloud given to calibrate
    command: calibrate
    input: datasets/file_height1.yaml
    exit: 2
    words: ["capture 'x'", "height1.pcd", "not organized"]
  - name: file_all_nan
    what: every point NaN
    command: validate
    input: datasets/file_all_nan.yaml
    exit: 2
    words: ["capture 'x'", "all_nan.pcd", "all 48 points are invalid"]
  - name: file_no_colour_no_image
    what: x y z only and no image given
    command: validate
    input: datasets/file_xyz_only.yaml
    exit: 2
    words: ["capture 'x'", "xyz_only.pcd", "no rgb, rgba or intensity field", "add 'image:'"]
  - name: file_infinities
    what: two points with an infinite z; they are invalid points, and said so
    command: validate
    input: datasets/file_infinities.yaml
    exit: 0
    words: ["warning: capture 'x'", "infinities.pcd", "2 points with infinite coordinates were treated as invalid", "ok: the dataset is valid"]
  - name: image_wrong_size
    what: a 5 x 4 image for an 8 x 6 cloud
    command: validate
    input: datasets/image_wrong_size.yaml
    exit: 2
    words: ["capture 'x'", "small.png", "is 5 x 4", "xyz_only.pcd is 8 x 6", "pixel-aligned"]
  - name: image_16bit
    what: a 16-bit grey image is supported, and said so
    command: validate
    input: datasets/image_16bit.yaml
    exit: 0
    words: ["image 16-bit grey", "ok: the dataset is valid"]
  - name: image_unreadable
    what: an image file that is text
    command: validate
    input: datasets/image_unreadable.yaml
    exit: 2
    words: ["capture 'x'", "junk.png", "not a readable image"]
  - name: image_missing
    what: an image path that does not exist
    command: validate
    input: datasets/image_missing.yaml
    exit: 2
    words: ["capture 'x'", "does_not_exist.png", "image not found"]
  - name: inspect_single_truncated
    what: inspect on one truncated PCD
    command: inspect
    input: pcd/truncated_binary.pcd
    args: ["--rows", "7", "--cols", "9", "--spacing", "20"]
    exit: 2
    words: ["truncated_binary.pcd", "truncated"]
  - name: inspect_single_gigabytes
    what: inspect on one PCD whose header claims gigabytes
    command: inspect
    input: pcd/gigabytes.pcd
    args: ["--rows", "7", "--cols", "9", "--spacing", "20"]
    exit: 2
    words: ["gigabytes.pcd", "truncated, or its header is corrupt"]

  # ---------------------------------------------------------------- dataset.yaml (static)
  - name: yaml_syntax_error
    what: an unclosed [ in board.rows
    command: validate
    input: datasets/yaml_syntax_error.yaml
    exit: 2
    words: ["yaml_syntax_error.yaml:8", "not valid YAML", "check the brackets"]
  - name: unknown_key
    what: "'unit:' instead of 'units:'"
    command: validate
    input: datasets/unknown_key.yaml
    exit: 2
    words: ["unknown_key.yaml:2", "'unit'", "unknown key", "the keys allowed here are"]
  - name: wrong_type
    what: "'rows: seven'"
    command: validate
    input: datasets/wrong_type.yaml
    exit: 2
    words: ["wrong_type.yaml:7", "'board.rows'", "expected a whole number", "'seven'"]
  - name: key_twice
    what: board.spacing given twice
    command: validate
    input: datasets/key_twice.yaml
    exit: 2
    words: ["key_twice.yaml:", "'board.spacing'", "given twice"]
  - name: duplicate_ids
    what: two captures with id 'x'
    command: validate
    input: datasets/duplicate_ids.yaml
    exit: 2
    words: ["duplicate_ids.yaml:", "'captures[2].id'", "capture id 'x' is used twice", "ids must be unique"]
  - name: marker_outside_grid
    what: a contact on marker [7, 0] of a 7 x 9 grid
    command: validate
    input: datasets/marker_outside_grid.yaml
    exit: 2
    words: ["marker_outside_grid.yaml:", "'contacts[1].marker'", "marker [7, 0] is outside the 7 x 9 grid"]
  - name: two_captures_static
    what: a dataset of two captures
    command: validate
    input: datasets/two_captures.yaml
    exit: 2
    words: ["two_captures.yaml:", "'captures'", "has 2", "at least 3"]
  - name: contacts_in_metres_static
    what: contacts written in metres (0.3, 0.4, ...) in a millimetre dataset
    command: validate
    input: datasets/contacts_in_metres.yaml
    exit: 2
    words: ["contacts_in_metres.yaml:", "'contacts'", "look like metres", "marker [0, 0]", "marker [6, 8]", "in mm"]

  # ---------------------------------------------------------------- generated from the simulator
  - name: control_good
    what: the unchanged simulated base (captures origin, x, y); must calibrate, so that every recipe below fails for its own reason
    command: calibrate
    recipe: unchanged
    exit: 0
    words: ["tool_T_sensor", "checks: mean"]
  - name: two_captures
    what: the simulated dataset with capture 'y' left out
    command: calibrate
    recipe: two_captures
    exit: 2
    words: ["'captures'", "has 2", "at least 3"]
  - name: collinear_moves
    what: captures origin, x and x_half, all along base X
    command: calibrate
    recipe: collinear_moves
    exit: 1
    words: ["the robot moves are collinear", "all along base X", "add a capture moved 60 mm along base Y from capture 'origin'"]
  - name: tiny_moves
    what: captures origin, tiny_x and tiny_y moved by 0.01 mm
    command: calibrate
    recipe: tiny_moves
    exit: 1
    words: ["the robot did not move between the captures", "add captures moved at least", "along base X and along base Y from capture 'origin'"]
  - name: cloud_units_1000
    what: every cloud scaled by 1/1000 (metres) while dataset.yaml says cloud_units mm
    command: calibrate
    recipe: cloud_units_1000
    exit: 2
    words: ["capture 'origin'", "looks like metres", "set sensor: cloud_units: m"]
    absent: ["no planar region"]
  - name: board_missing
    what: the board blanked out of capture 'y''s image
    command: calibrate
    recipe: board_missing
    exit: 1
    words: ["capture 'y'", "board was not found in the image", "check that the whole board is in view"]
  - name: board_partly_out_of_view
    what: capture 'x' shifted sideways so that two marker columns at one end are outside the image
    command: calibrate
    recipe: board_partly_out_of_view
    exit: 1
    words: ["capture 'x'", "board was not found in the image", "check that the whole board is in view"]
  - name: board_rotated
    what: capture 'y''s organized cloud and image rotated 180 deg in the grid (point i -> N-1-i)
    command: calibrate
    recipe: board_rotated
    exit: 1
    words: ["capture 'y'", "turned 180 deg relative to capture 'origin'", "rotated or mirrored", "capture again"]
  - name: board_mirrored
    what: capture 'x''s organized cloud and image mirrored left-right (u -> W-1-u); its grid is then left-handed against its points, refused when loaded (exit 2; was exit 1, "mirrored relative to capture 'origin'")
    command: calibrate
    recipe: board_mirrored
    exit: 2
    words: ["capture 'x'", "left-handed against its grid", "ReverseX", "turn it off and capture again"]
  - name: contacts_in_metres
    what: every contact divided by 1000
    command: calibrate
    recipe: contacts_in_metres
    exit: 2
    words: ["'contacts'", "marker [6, 0]", "marker [0, 8]", "150 mm apart on the board", "look like metres", "in mm"]
  - name: contacts_disagree
    what: the four contacts offset by 0.5 to 1 mm in different directions
    command: calibrate
    recipe: contacts_disagree
    exit: 1
    words: ["no two of the 4 contacts agree", "re-touch the markers", "contacts[0] (marker [6, 0])", "contacts[3] (marker [6, 8])"]
  - name: contacts_disagree_table
    what: the same; the table of contacts must not garble its distances ("nearest other contacts[0].800 mm")
    command: calibrate
    recipe: contacts_disagree
    exit: 1
    words: ["no two of the 4 contacts agree", "mm from the median of the contacts"]
    absent: ["other contacts["]
  - name: validate_cloud_units_1000
    what: validate refuses the scaled clouds as calibrate does, saying what they look like
    command: validate
    recipe: cloud_units_1000
    exit: 2
    words: ["capture 'origin'", "FAILED", "looks like metres", "cloud_units: m"]
    absent: ["ok: the dataset is valid"]

  # ---------------------------------------------------------------- the output folder
  # The good simulated dataset (recipe unchanged): the run itself succeeds, only --out is bad.
  - name: out_below_a_file
    what: --out DIR where a parent of DIR is a regular file
    command: calibrate
    recipe: unchanged
    out: below_a_file
    exit: 2
    words: ["cannot create the output folder", "choose another with --out"]
  - name: out_is_a_file
    what: --out names an existing regular file
    command: calibrate
    recipe: unchanged
    out: is_a_file
    exit: 2
    words: ["cannot create the output folder", "out_file", "not a directory", "choose another with --out"]
  - name: out_report_json_taken
    what: --out holds calibration.yaml and a folder named report.json
    command: calibrate
    recipe: unchanged
    out: report_json_is_a_folder
    exit: 2
    words: ["cannot write", "report.json"]
  - name: out_report_html_taken
    what: --out holds calibration.yaml and a folder named report.html
    command: calibrate
    recipe: unchanged
    out: report_html_is_a_folder
    exit: 2
    words: ["cannot write", "report.html"]
  # ------------------------------------ other capture formats (issue 13): PLY and depth maps
  - name: ply_good
    what: an organized binary PLY (obj_info 8 x 6, uchar intensity, an empty face element after the vertices)
    command: validate
    input: datasets/ply_good.yaml
    exit: 0
    words: ["intensity (uchar)", "ok: the dataset is valid"]
  - name: ply_count
    what: a PLY of 40 vertices whose obj_info says 8 x 6
    command: validate
    input: datasets/ply_count.yaml
    exit: 2
    words: ["capture 'x'", "ply_count.ply", "holds 40 vertices but its grid is 8 x 6", "export it organized"]
  - name: ply_no_grid
    what: a PLY without obj_info num_cols / num_rows and no image to take the size from
    command: validate
    input: datasets/ply_no_grid.yaml
    exit: 2
    words: ["capture 'x'", "ply_no_grid.ply", "not organized", "obj_info num_cols", "add 'image:'"]
  - name: ply_no_z
    what: a PLY whose vertices have x y but no z
    command: validate
    input: datasets/ply_no_z.yaml
    exit: 2
    words: ["capture 'x'", "ply_no_z.ply", "no vertex property 'z'", "needs x y z"]
  - name: ply_type_unknown
    what: a PLY property of type half
    command: validate
    input: datasets/ply_type.yaml
    exit: 2
    words: ["capture 'x'", "ply_type.ply", "unknown type 'half'", "export the capture again"]
  - name: ply_list_in_vertex
    what: a list property in the vertex element
    command: validate
    input: datasets/ply_list.yaml
    exit: 2
    words: ["capture 'x'", "ply_list.ply", "list property 'neighbours'", "one point per vertex"]
  - name: ply_truncated
    what: a binary PLY cut in half
    command: validate
    input: datasets/ply_truncated.yaml
    exit: 2
    words: ["capture 'x'", "ply_truncated.ply", "truncated", "624 bytes", "copy the capture again"]
  - name: ply_gigabytes
    what: a big-endian PLY header claiming 120 billion vertices over 624 bytes of data
    command: validate
    input: datasets/ply_gigabytes.yaml
    exit: 2
    words: ["capture 'x'", "ply_gigabytes.ply", "header is corrupt", "copy the capture again"]
  - name: depth_and_cloud
    what: capture 'x' gives both cloud and depth
    command: validate
    input: datasets/depth_and_cloud.yaml
    exit: 2
    words: ["depth_and_cloud.yaml:17", "captures[1].depth", "not both"]
  - name: depth_no_image
    what: a depth capture without its image
    command: validate
    input: datasets/depth_no_image.yaml
    exit: 2
    words: ["depth_no_image.yaml:16", "captures[1].depth", "add 'image:'"]
  - name: depth_no_intrinsics
    what: a depth capture and no sensor.intrinsics
    command: validate
    input: datasets/depth_no_intrinsics.yaml
    exit: 2
    words: ["depth_no_intrinsics.yaml:15", "captures[1].depth", "sensor: intrinsics", "fx, fy, cx, cy"]
  - name: depth_no_units
    what: a depth capture and no sensor.depth_units
    command: validate
    input: datasets/depth_no_units.yaml
    exit: 2
    words: ["depth_no_units.yaml:15", "captures[1].depth", "depth_units: m, mm"]
  - name: depth_units_unknown
    what: sensor.depth_units cm
    command: validate
    input: datasets/depth_units_unknown.yaml
    exit: 2
    words: ["depth_units_unknown.yaml:4", "sensor.depth_units", "got 'cm'", "use m, mm or a positive number"]
  - name: depth_kind_unknown
    what: sensor.depth_kind radial (neither z nor range)
    command: validate
    input: datasets/depth_kind_unknown.yaml
    exit: 2
    words: ["depth_kind_unknown.yaml:5", "sensor.depth_kind", "got 'radial'", "use z (", "or range ("]
  - name: depth_fx_zero
    what: sensor.intrinsics with fx 0
    command: validate
    input: datasets/depth_fx_zero.yaml
    exit: 2
    words: ["depth_fx_zero.yaml:5", "sensor.intrinsics.fx", "must be a positive focal length"]
  - name: depth_distortion_4
    what: a distortion of 4 coefficients
    command: validate
    input: datasets/depth_distortion_4.yaml
    exit: 2
    words: ["depth_distortion_4.yaml:5", "sensor.intrinsics.distortion", "k1, k2, p1, p2, k3", "a list of 4"]
  - name: depth_fy_absurd
    what: sensor.intrinsics.fy of 1e300 (a typo's exponent)
    command: validate
    input: datasets/depth_fy_absurd.yaml
    exit: 2
    words: ["depth_fy_absurd.yaml:5", "sensor.intrinsics.fy", "1e+300 px is beyond any sensor's focal length", "check the value"]
  - name: depth_cy_absurd
    what: sensor.intrinsics.cy of -2.5e12
    command: validate
    input: datasets/depth_cy_absurd.yaml
    exit: 2
    words: ["depth_cy_absurd.yaml:5", "sensor.intrinsics.cy", "beyond any sensor's image", "check the value"]
  - name: depth_distortion_absurd
    what: a distortion coefficient of 1e300
    command: validate
    input: datasets/depth_distortion_absurd.yaml
    exit: 2
    words: ["depth_distortion_absurd.yaml:5", "sensor.intrinsics.distortion[4]", "beyond any lens's distortion coefficient"]
  - name: depth_units_absurd
    what: sensor.depth_units of 1e300 mm per stored value
    command: validate
    input: datasets/depth_units_absurd.yaml
    exit: 2
    words: ["depth_units_absurd.yaml:4", "sensor.depth_units", "outside any depth map's units", "check the value"]
  - name: depth_units_tiny
    what: sensor.depth_units of 1e-300 mm per stored value
    command: validate
    input: datasets/depth_units_tiny.yaml
    exit: 2
    words: ["depth_units_tiny.yaml:4", "sensor.depth_units", "outside any depth map's units"]
  - name: spacing_absurd
    what: board.spacing of 1.5e301 mm (was exit 0, the board's scale unchecked)
    command: validate
    input: datasets/spacing_absurd.yaml
    exit: 2
    words: ["spacing_absurd.yaml:9", "board.spacing", "beyond any printed board's lengths (1 m)", "check the value"]
  - name: spacing_tiny
    what: board.spacing of 1.5e-301 mm
    command: validate
    input: datasets/spacing_tiny.yaml
    exit: 2
    words: ["spacing_tiny.yaml:9", "board.spacing", "below any printed board's lengths"]
  - name: depth_intrinsics_unknown_key
    what: k1 given as a key of sensor.intrinsics
    command: validate
    input: datasets/depth_intrinsics_key.yaml
    exit: 2
    words: ["depth_intrinsics_key.yaml:5", "sensor.intrinsics.k1", "unknown key"]
  - name: depth_good
    what: an 8 x 6 16-bit depth PNG in 0.1 mm with its image
    command: validate
    input: datasets/depth_good.yaml
    exit: 0
    words: ["depth16.png", "ok: the dataset is valid"]
  - name: depth_image_size
    what: an 8 x 6 depth map with a 5 x 4 image
    command: validate
    input: datasets/depth_image_size.yaml
    exit: 2
    words: ["capture 'x'", "small.png", "is 5 x 4", "depth16.png is 8 x 6", "pixel-aligned"]
  - name: depth_8bit
    what: an 8-bit image given as the depth map
    command: validate
    input: datasets/depth_8bit.yaml
    exit: 2
    words: ["capture 'x'", "grey8.png", "8-bit", "16-bit PNG/TIFF"]
  - name: depth_small
    what: a 5 x 4 depth map with an 8 x 6 image
    command: validate
    input: datasets/depth_small.yaml
    exit: 2
    words: ["capture 'x'", "grey8.png", "is 8 x 6", "depth16_small.png is 5 x 4"]
