find_package(Catch2 2 REQUIRED)
include(Catch)

# Catch2's main, compiled once.
add_library(gantrycal_test_main OBJECT support/catch_main.cpp)
target_link_libraries(gantrycal_test_main PUBLIC Catch2::Catch2)

if(EXISTS "${GANTRYCAL_REAL_DATA}")
  message(STATUS "gantrycal: real test data at ${GANTRYCAL_REAL_DATA}")
else()
  message(WARNING "gantrycal: no real test data at ${GANTRYCAL_REAL_DATA}; "
                  "the tests that read it will report themselves SKIPPED")
endif()

# gantrycal_add_test(NAME SOURCES... LIBS ...): one Catch2 executable, each TEST_CASE a ctest test.
# A test that prints "GANTRYCAL SKIPPED" (test/support/test_support.h) is reported by ctest as skipped.
function(gantrycal_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES} $<TARGET_OBJECTS:gantrycal_test_main>)
  target_link_libraries(${name} PRIVATE Catch2::Catch2 ${ARG_LIBS} pcl_io)  # tests write and read PCD with PCL too
  # ... and images with OpenCV's imgcodecs, the independent reference for filters/image_io.h;
  # libpng and libjpeg to write the odd files cv::imwrite cannot (palette PNG, CMYK JPEG).
  target_link_libraries(${name} PRIVATE opencv_imgcodecs PNG::PNG JPEG::JPEG)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_compile_definitions(${name} PRIVATE
    GANTRYCAL_REAL_DATA="${GANTRYCAL_REAL_DATA}"
    GANTRYCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    GANTRYCAL_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gantrycal_warnings(${name})
  # -w NoTests: a ctest test whose name does not select its test case fails instead of passing
  # without running anything (a ';' in a TEST_CASE name splits it in two; do not use one).
  catch_discover_tests(${name}
    TEST_PREFIX "${name}:"
    EXTRA_ARGS -w NoTests
    PROPERTIES SKIP_REGULAR_EXPRESSION "GANTRYCAL SKIPPED")
endfunction()

file(GLOB CALIB_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/calib/*.cpp)
if(CALIB_TEST_SOURCES)
  gantrycal_add_test(test_calib SOURCES ${CALIB_TEST_SOURCES} LIBS gantrycal::calib ${OpenCV_LIBS})
endif()
file(GLOB FILTERS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/filters/*.cpp)
if(FILTERS_TEST_SOURCES)
  gantrycal_add_test(test_filters SOURCES ${FILTERS_TEST_SOURCES} LIBS gantrycal::filters)
endif()
file(GLOB PIPELINE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pipeline/*.cpp)
if(PIPELINE_TEST_SOURCES)
  gantrycal_add_test(test_pipeline SOURCES ${PIPELINE_TEST_SOURCES} LIBS gantrycal::pipeline)
  add_dependencies(test_pipeline gantrycal)  # test_cli.cpp runs the command line
endif()
# Issue 17 (footprint): --shard of batch and regress, the PCD writer and the loader's one pass.
file(GLOB FOOTPRINT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/footprint/*.cpp)
gantrycal_add_test(test_footprint SOURCES ${FOOTPRINT_TEST_SOURCES} LIBS gantrycal::pipeline)
add_dependencies(test_footprint gantrycal)  # test_shard.cpp runs the command line
# report.html rendered in headless Chromium (issue 16); each test says GANTRYCAL SKIPPED where
# chromium is absent (scripts/setup installs it as a test dependency).
file(GLOB BROWSER_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/browser/*.cpp)
if(BROWSER_TEST_SOURCES)
  gantrycal_add_test(test_browser SOURCES ${BROWSER_TEST_SOURCES} LIBS gantrycal::pipeline)
  add_dependencies(test_browser gantrycal)  # calibrates samples/demo with the command line
endif()

# The installed package builds a user's program (samples/library_example) and it runs.
add_test(NAME install:library_example_builds_against_installed_tree
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/check_install.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR}/test_scratch/install)
set_tests_properties(install:library_example_builds_against_installed_tree PROPERTIES TIMEOUT 900)

# The stored demo still calibrates as expected (samples/demo/expected.yaml).
add_test(NAME regress:samples_demo COMMAND gantrycal regress ${PROJECT_SOURCE_DIR}/samples/demo)
# The regression datasets, rendered at test time from their recipes (samples/regression/rendered.sh),
# then calibrated and compared with samples/regression/rendered/*/expected.yaml.
add_test(NAME regress:render COMMAND ${PROJECT_SOURCE_DIR}/samples/regression/rendered.sh $<TARGET_FILE:gantrycal>
                                     ${PROJECT_BINARY_DIR}/test_scratch/rendered_regression)
set_tests_properties(regress:render PROPERTIES FIXTURES_SETUP rendered_regression)
add_test(NAME regress:rendered COMMAND gantrycal regress ${PROJECT_BINARY_DIR}/test_scratch/rendered_regression)
set_tests_properties(regress:rendered PROPERTIES FIXTURES_REQUIRED rendered_regression)
option(GANTRYCAL_BENCHMARKS "Build the benchmarks (test/bench) and their smoke test" ON)
if(GANTRYCAL_BENCHMARKS)
  add_subdirectory(bench)  # benchmarks; ctest runs them once as a smoke test (bench:smoke)
endif()
add_subdirectory(fuzz)  # fuzz targets; replayed by every build, fuzzed in build-asan (issue 7)
