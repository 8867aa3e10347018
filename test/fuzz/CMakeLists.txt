# Fuzz targets (issue 7): the capture loader on PCD bytes and the dataset parser on YAML bytes;
# (issue 13) the PLY reader on PLY bytes; (issue 17) the image reader on PNG / JPEG / TIFF / BMP
# bytes.
#
# Every build compiles each target with a small replay main (replay_main.cpp) and ctest runs the
# seed corpus and every kept finding through it (fuzz:replay_<name>), so a fixed crash stays
# fixed under gcc too. With -DGANTRYCAL_FUZZ=ON (clang; scripts/test does this in build-asan/)
# the real libFuzzer executables are built as well and ctest runs each for
# GANTRYCAL_FUZZ_SECONDS (fuzz:<name>). By hand, for longer:
#   build-asan/test/fuzz/fuzz_capture_loader -max_len=65536 WORK_DIR test/fuzz/corpus/capture_loader
set(GANTRYCAL_FUZZ_SECONDS 60 CACHE STRING "Seconds each fuzz target runs in ctest")

set(_fuzz_targets capture_loader dataset_parser ply_reader image_io)
set(_fuzz_lib_capture_loader gantrycal::filters)
set(_fuzz_lib_ply_reader gantrycal::filters)
set(_fuzz_lib_image_io gantrycal::filters)
set(_fuzz_lib_dataset_parser gantrycal::pipeline)

foreach(name IN LISTS _fuzz_targets)
  add_executable(fuzz_${name}_replay fuzz_${name}.cpp replay_main.cpp)
  target_link_libraries(fuzz_${name}_replay PRIVATE ${_fuzz_lib_${name}} opencv_imgcodecs)  # fuzz_ply_reader writes an image
  gantrycal_warnings(fuzz_${name}_replay)
  add_test(NAME fuzz:replay_${name}
           COMMAND fuzz_${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  if(GANTRYCAL_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_libraries(fuzz_${name} PRIVATE ${_fuzz_lib_${name}} opencv_imgcodecs)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    gantrycal_warnings(fuzz_${name})
    add_test(NAME fuzz:${name}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:fuzz_${name}>
                     ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_CURRENT_BINARY_DIR}/work_${name}
                     ${GANTRYCAL_FUZZ_SECONDS})
    set_tests_properties(fuzz:${name} PROPERTIES TIMEOUT 900)
  endif()
endforeach()

# Writes the capture loader's seed corpus (see make_seed_corpus.cpp); not run by ctest.
add_executable(fuzz_make_seed_corpus EXCLUDE_FROM_ALL make_seed_corpus.cpp)
target_link_libraries(fuzz_make_seed_corpus PRIVATE gantrycal::filters pcl_io)  # writes its seeds with PCL io
