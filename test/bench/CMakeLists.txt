# Benchmarks (issue 6): Catch2 v2 BENCHMARKs in one executable, gantrycal_bench, with its own main
# (bench_main.cpp; every file defines CATCH_CONFIG_ENABLE_BENCHMARKING before catch.hpp). Full run and how to read it: docs/benchmarks.md.
#
#   build/test/bench/gantrycal_bench                      # all benchmarks, Catch's default samples
#   build/test/bench/gantrycal_bench --benchmark-samples 10 --benchmark-no-analysis
#
# The ctest test below is only a smoke run (one sample, no timing thresholds) so the benchmarks
# keep building and running; it says nothing about speed.
add_executable(gantrycal_bench bench_main.cpp bench_stages.cpp bench_process.cpp bench_formats.cpp)
target_link_libraries(gantrycal_bench PRIVATE Catch2::Catch2 gantrycal::pipeline pcl_io ${OpenCV_LIBS})  # bare PCL loads
gantrycal_warnings(gantrycal_bench)
# The bare PCL program the start-up and memory budgets of issue 17 compare the tool with
# (docs/benchmarks.md, "Start-up"): loads one PCD with pcl_io and exits.
add_executable(gantrycal_bare_pcl_load bare_pcl_load.cpp)
target_link_libraries(gantrycal_bare_pcl_load PRIVATE pcl_common pcl_io)
target_include_directories(gantrycal_bare_pcl_load SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
gantrycal_warnings(gantrycal_bare_pcl_load)
add_executable(gantrycal_peak_rss peak_rss.cpp)  # bench_process.cpp measures peak memory through it
gantrycal_warnings(gantrycal_peak_rss)
target_compile_definitions(gantrycal_bench PRIVATE GANTRYCAL_TOOL="$<TARGET_FILE:gantrycal>"
                                                   GANTRYCAL_PEAK_RSS="$<TARGET_FILE:gantrycal_peak_rss>"
                                                   GANTRYCAL_BARE_PCL_LOAD="$<TARGET_FILE:gantrycal_bare_pcl_load>")
add_dependencies(gantrycal_bench gantrycal gantrycal_peak_rss gantrycal_bare_pcl_load)  # bench_process.cpp runs the tool

add_test(NAME bench:smoke
         COMMAND gantrycal_bench --benchmark-samples 1 --benchmark-no-analysis --benchmark-warmup-time 0)
set_tests_properties(bench:smoke PROPERTIES TIMEOUT 900 ENVIRONMENT "GANTRYCAL_BENCH_BATCH=2;GANTRYCAL_BENCH_RUNS=1")
