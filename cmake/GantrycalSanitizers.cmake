# Sanitizer and fuzzing builds (issue 7; scripts/test runs them in build-asan/).
#
#   -DGANTRYCAL_SANITIZE=ON  the project's own code (libraries, tool, tests) built with
#                            AddressSanitizer + UndefinedBehaviorSanitizer; any UB report aborts.
#   -DGANTRYCAL_FUZZ=ON      also builds the libFuzzer targets in test/fuzz (needs clang).
#
# Third-party libraries (PCL, OpenCV, Ceres, ...) are Debian's uninstrumented builds: ASan still
# checks every access our code makes to their memory, and catches crashes inside them.
option(GANTRYCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GANTRYCAL_FUZZ "Build the libFuzzer targets (clang only)" OFF)

if(GANTRYCAL_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "GANTRYCAL_FUZZ=ON needs clang (libFuzzer): configure with "
                      "-DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++")
endif()
if(GANTRYCAL_FUZZ)
  set(GANTRYCAL_SANITIZE ON CACHE BOOL "" FORCE)  # fuzzing without ASan finds little
endif()

if(GANTRYCAL_SANITIZE)
  set(_gantrycal_san -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    # vptr checks need RTTI of third-party classes compiled without -fsanitize: they give false reports.
    list(APPEND _gantrycal_san -fno-sanitize=vptr)
  endif()
  add_compile_options(${_gantrycal_san})
  add_link_options(${_gantrycal_san})
  if(GANTRYCAL_FUZZ)
    # Coverage instrumentation for the code under test; the fuzz executables add -fsanitize=fuzzer.
    add_compile_options(-fsanitize=fuzzer-no-link)
  endif()
endif()
