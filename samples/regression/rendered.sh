#!/usr/bin/env bash
# The regression datasets: their captures are rendered when the tests run, not stored. Each recipe
# below is simulated into OUT/NAME, beside the expected.yaml kept in
# samples/regression/rendered/NAME/. ctest runs it (regress:render) before `gantrycal regress OUT`
# (regress:rendered).
#
#   rendered.sh GANTRYCAL OUT            render them into OUT
#   rendered.sh GANTRYCAL OUT --update   render them, then write each fresh expected.yaml back here
#                                        (only when a change is meant to alter the results; review
#                                        the diff)
#
# The simulator is deterministic for one build (the same options give the same bytes), but GCC's
# Release build and the sanitizer pass's clang build render the last bits of some floats
# differently (the maths library and constant folding), so a scene's results move a little with
# the compiler. On the clean scenes that stays far inside the default tolerances (0.0003 deg,
# 0.002 mm); the noisy time-of-flight scene turns it into 0.0023 deg and 0.016 mm, so its
# expected.yaml allows 0.005 deg and 0.04 mm (--update keeps a scene's tolerances).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
gantrycal="$1"
out="$2"
update="${3:-}"
small=(--preset paper --width 400 --height 320 --force)

scene() {  # scene NAME -- simulate options...
  local name="$1"
  shift 2
  "$gantrycal" --quiet simulate "$out/$name" "${small[@]}" "$@"
  if [ -f "$here/rendered/$name/expected.yaml" ]; then
    cp "$here/rendered/$name/expected.yaml" "$out/$name/expected.yaml"
  elif [ "$update" = --update ]; then
    # A new scene: an expectation with the regression suite's truth tolerances, filled by --update.
    printf 'format: gantrycal-expected/1\nexit_code: 0\ntruth:\n  rotation_deg: 0.1\n  translation_mm: 0.6\n' \
      > "$out/$name/expected.yaml"
  else
    echo "rendered.sh: no expected.yaml for '$name' in $here/rendered; run with --update" >&2
    exit 1
  fi
}

mkdir -p "$out"
# The first regression datasets (stored until issue 30; the same recipes).
scene paper_like                 -- --seed 101
scene more_moves_with_z          -- --seed 102 --move 60,0,0 --move 0,60,0 --move 0,0,40 --move 45,45,-20
scene circles_light_on_dark      -- --seed 103 --pattern circles --print light_on_dark
scene cloud_in_metres            -- --seed 104 --cloud-units m
scene holes_over_markers         -- --seed 105 --holes-on-markers 3
scene one_bad_contact            -- --seed 106 --contact-offset '#4:0,1,0'
# Three contacts off by 0.5 to 1 mm: no consensus, exit 1 naming the contacts.
scene contacts_disagree          -- --seed 107 --contact-offset '#1:0.5,0.5,0' --contact-offset '#3:0,-1,0' --contact-offset '#4:1,0,0'
scene clutter_on_table           -- --seed 108 --clutter 3
# A fixed sensor over the table (mounting: eye_to_hand, issue 15): 3 views of the static board, 5
# touched markers, the 2nd touched 1 mm off (named and left out); truth.yaml holds base_T_sensor.
scene fixed_sensor_one_bad_touch -- --seed 109 --mounting eye_to_hand --views 3 --contacts 5 --contact-offset '#2:0,1,0'

# The scenes of what broke on real data (issue 24).
# A fixture plate along the left of the view, 57 mm nearer than the board and larger in view: the
# nearest large plane is not the board (segmentation took it, and the board was not found there).
scene nearer_plate       -- --seed 110 --plate -150,0,160,300,60
# A stripe 40 px wide without depth across the board, 8 deg to the rows (a structured-light
# sensor's shadow or a reflection): the board's plane is split in two.
scene band_without_depth -- --seed 111 --depth-band 40,8
# 16-bit depth maps that hold the distance along each pixel's ray, declared sensor.depth_kind: range.
scene range_depth_map    -- --seed 112 --format depth_png --depth-kind range
# A time-of-flight-like sensor: 1 mm of depth noise, 3 mm on dark print, white squares saturated
# (60 % of their pixels without depth), 2 % dropouts.
scene noisy_tof          -- --seed 113 --depth-noise 1.0 --dark-depth-noise-factor 3 --light-dropouts 0.6 --dropouts 0.02

# A rotary C axis (issue 29), leaning 0.3 deg towards +X and 0.2 deg towards -Y, the TCP 31.6 mm off
# it, the encoder reading 0.1 % short. Before C the tool turns and the sensor does not: the first
# contact's marker touched at six C angles gives the axis, the TCP's offset and the encoder's scale.
# Their truth bounds in expected.yaml are about 4 of the calibration's printed 1 sigma (the tilt's,
# the offset's across the axis over its two directions, the encoder scale's; this draw's encoder
# scale lies 3.5 sigma from the truth); after C the captures measure the axis 15x better.
scene c_axis_before      -- --seed 114 --c-axis before_c --c-offset 30,10,0 --c-tilt 0.3,-0.2 --c-scale 1.001
# After C the sensor turns with the tool: the origin and the first move captured again at C = 90,
# 180 and 270 (the chessboard numbered as each turned view shows it, renumbered from the moves).
scene c_axis_after       -- --seed 115 --c-axis after_c --c-offset 30,10,0 --c-tilt 0.3,-0.2 --c-scale 1.001

if [ "$update" = --update ]; then
  "$gantrycal" regress "$out" --update
  for d in "$out"/*/; do
    name="$(basename "$d")"
    mkdir -p "$here/rendered/$name"
    cp "$d/expected.yaml" "$here/rendered/$name/expected.yaml"
  done
fi
