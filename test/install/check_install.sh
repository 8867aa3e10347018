#!/usr/bin/env bash
# Installs gantrycal into a scratch prefix, builds samples/library_example against the installed
# package (find_package(gantrycal)) and runs it on a simulated dataset: what a user's own CMake/PCL
# project does; then the same with a C++-only consumer (test/install/cxx_only, project(x CXX)).
#   check_install.sh BUILD_DIR SOURCE_DIR WORK_DIR
set -euo pipefail
build="$1"; src="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work"
cmake --install "$build" --prefix "$work/prefix" >/dev/null
# The exported targets carry no build machine's paths and no PCL-internal definitions (those come
# with PCL's own targets, found again on the user's machine): only the prefix's include folder.
targets=$(find "$work/prefix" -name gantrycalTargets.cmake)
test -n "$targets"
props=$(grep -E '^[[:space:]]*INTERFACE_[A-Z_]+ ' "$targets")
echo "$props"
test "$(grep -c 'INTERFACE_INCLUDE_DIRECTORIES "${_IMPORT_PREFIX}/include"$' <<< "$props")" -eq 3
if grep -E 'INTERFACE_COMPILE_DEFINITIONS|INTERFACE_COMPILE_OPTIONS|DISABLE_|"/|;/' <<< "$props"; then
  echo "the installed package's interface carries the build machine's details (above)"; exit 1
fi
# The version file refuses another 0.y (before 1.0 a minor version breaks the API), accepts its own.
mkdir -p "$work/version_old" "$work/version_new"
for v in old new; do
  request=$([ "$v" = old ] && echo 0.1 || echo "$(sed -n 's/^project(gantrycal VERSION \([0-9]*\.[0-9]*\).*/\1/p' "$src/CMakeLists.txt")")
  printf 'cmake_minimum_required(VERSION 3.25)\nproject(v CXX)\nfind_package(gantrycal %s REQUIRED)\n' "$request" \
    > "$work/version_$v/CMakeLists.txt"
done
if cmake -S "$work/version_old" -B "$work/version_old/build" -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/version_old.log" 2>&1; then
  echo "find_package(gantrycal 0.1) accepted the installed package"; exit 1
fi
grep -q 'compatible with requested version "0.1"' "$work/version_old.log"
cmake -S "$work/version_new" -B "$work/version_new/build" -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/version_new.log" 2>&1 \
  || { cat "$work/version_new.log"; exit 1; }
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
