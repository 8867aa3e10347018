#!/usr/bin/env bash
# The regression datasets whose captures are rendered when the tests run instead of stored: each
# recipe below is simulated (the simulator is deterministic: the same options give the same bytes)
# into OUT/NAME, beside the expected.yaml kept in samples/regression/rendered/NAME/. ctest runs it
# (regress:render) before `gantrycal regress OUT` (regress:rendered).
#
#   rendered.sh GANTRYCAL OUT            render them into OUT
#   rendered.sh GANTRYCAL OUT --update   render them, then write each fresh expected.yaml back here
#                                        (only when a change is meant to alter the results; review
#                                        the diff)
#
# The scenes are what broke on real data (issue 24): a plane nearer the sensor than the board, a
# band of the board without depth, depth maps that hold range, a noisier (time-of-flight) sensor.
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

if [ "$update" = --update ]; then
  "$gantrycal" regress "$out" --update
  for d in "$out"/*/; do
    name="$(basename "$d")"
    mkdir -p "$here/rendered/$name"
    cp "$d/expected.yaml" "$here/rendered/$name/expected.yaml"
  done
fi
