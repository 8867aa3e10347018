#!/usr/bin/env bash
# Regenerates the stored regression datasets with the simulator and their expected.yaml from a
# fresh run. Run from anywhere after building:  samples/regression/make.sh
# Only rerun it when a change is meant to alter the results; then review the diff of expected.yaml.
# The stored captures were rendered by an earlier simulator: today's renders other bytes for some
# of them (the noise streams changed since), so a rerun replaces the captures too. New scenes are
# not stored: rendered.sh renders them when the tests run.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
gantrycal="${GANTRYCAL:-$here/../../build/apps/gantrycal}"
small=(--preset paper --width 400 --height 320 --force)

dataset() {  # dataset NAME EXIT_CODE ERROR_WORDS TRUTH_ROT_DEG TRUTH_T_MM -- simulate options...
  local name="$1" code="$2" words="$3" rot="$4" tmm="$5"
  shift 6
  "$gantrycal" --quiet simulate "$here/$name" "${small[@]}" "$@"
  {
    echo "format: gantrycal-expected/1"
    echo "exit_code: $code"
    [ -n "$words" ] && echo "error_contains: \"$words\""
    if [ "$code" = 0 ]; then
      echo "truth:"
      echo "  rotation_deg: $rot"
      echo "  translation_mm: $tmm"
    fi
  } > "$here/$name/expected.yaml"
}

dataset paper_like           0 "" 0.1 0.6 -- --seed 101
dataset more_moves_with_z    0 "" 0.1 0.6 -- --seed 102 --move 60,0,0 --move 0,60,0 --move 0,0,40 --move 45,45,-20
dataset circles_light_on_dark 0 "" 0.1 0.6 -- --seed 103 --pattern circles --print light_on_dark
dataset cloud_in_metres      0 "" 0.1 0.6 -- --seed 104 --cloud-units m
dataset clutter_on_table     0 "" 0.1 0.6 -- --seed 108 --clutter 3
dataset holes_over_markers   0 "" 0.1 0.6 -- --seed 105 --holes-on-markers 3
dataset one_bad_contact      0 "" 0.1 0.6 -- --seed 106 --contact-offset '#4:0,1,0'
dataset contacts_disagree    1 "contact" 0 0 -- --seed 107 --contact-offset '#1:0.5,0.5,0' --contact-offset '#3:0,-1,0' --contact-offset '#4:1,0,0'
# A fixed sensor over the table (mounting: eye_to_hand, issue 15): 3 views of the static board, 5
# touched markers, the 2nd touched 1 mm off (named and left out); truth.yaml holds base_T_sensor.
dataset fixed_sensor_one_bad_touch 0 "" 0.15 1.0 -- --seed 109 --mounting eye_to_hand --views 3 --contacts 5 --contact-offset '#2:0,1,0'

"$gantrycal" regress "$here" --update
