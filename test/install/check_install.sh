#!/usr/bin/env bash
# Installs gantrycal into a scratch prefix, builds samples/library_example against the installed
# package (find_package(gantrycal)) and runs it on a simulated dataset: what a user's own CMake/PCL
# project does; then the same with a C++-only consumer (test/install/cxx_only, project(x CXX)).
#   check_install.sh BUILD_DIR SOURCE_DIR WORK_DIR
set -euo pipefail
build="$1"; src="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work"
cmake --install "$build" --prefix "$work/prefix" >/dev/null
cmake -S "$src/samples/library_example" -B "$work/example" -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/example" -j2 >/dev/null
# A consumer declared project(x CXX), as CMake users write it: the package must not need C.
cmake -S "$src/test/install/cxx_only" -B "$work/cxx_only" -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/cxx_only.log" 2>&1 || { cat "$work/cxx_only.log"; exit 1; }
cmake --build "$work/cxx_only" -j2 >/dev/null
"$work/prefix/bin/gantrycal" --quiet simulate "$work/sim" --preset demo --seed 5
# The first contact of the dataset: "- marker: [r, c]" then "base: [x, y, z]".
marker=$(grep -A1 '^contacts:' "$work/sim/dataset.yaml" | sed -n 's/.*marker: \[\(.*\), \(.*\)\]/\1 \2/p')
base=$(grep -A2 '^contacts:' "$work/sim/dataset.yaml" | sed -n 's/.*base: \[\(.*\), \(.*\), \(.*\)\]/\1 \2 \3/p')
robots=$(sed -n 's/.*robot: \[\(.*\), \(.*\), \(.*\)\]/\1 \2 \3/p' "$work/sim/dataset.yaml")
args=()
i=0
while read -r x y z; do
  args+=("$work/sim/$(sed -n 's/.*cloud: //p' "$work/sim/dataset.yaml" | sed -n "$((i + 1))p")" "$x" "$y" "$z")
  i=$((i + 1))
done <<< "$robots"
cd "$work"
out=$("$work/example/calibrate_my_cell" 7 9 15 "${args[@]}" --contact $marker $base)
echo "$out"
grep -q "tool_T_sensor" <<< "$out"
test -s "$work/markers_0.pcd"
echo "library example: ok"
"$work/cxx_only/cxx_consumer" "$work/sim" "$work/cxx_roundtrip.pcd"
