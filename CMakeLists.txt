cmake_minimum_required(VERSION 3.25)
# C is enabled on purpose: Debian 12's PCL config loads VTK, whose VTK::mpi target needs MPI::MPI_C.
# The version of the library's API and file formats (CHANGELOG.md): before 1.0 a minor version
# is a breaking change, so the package accepts only requests of its own 0.y (SameMinorVersion).
project(gantrycal VERSION 0.2.11 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GANTRYCAL_BUILD_TESTS "Build the test suite" ON)
option(GANTRYCAL_WERROR "Treat warnings in gantrycal's own code as errors" OFF)
# Real captures made by others (see ../shared/data/real/README.md). Read in place, never copied.
# When the folder does not exist the tests that need it report themselves as skipped.
set(GANTRYCAL_REAL_DATA "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data/real" CACHE PATH
    "Folder with the real captures used by the tests")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GantrycalWarnings)
include(GantrycalSanitizers)
include(GantrycalLayer)
include(GantrycalEmbedStylesheet)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(PCL 1.12 REQUIRED COMPONENTS common io sample_consensus segmentation)
# No imgcodecs: it loads GDAL and ~140 shared libraries into every process (issue 17). Images are
# read and written through libpng, libtiff and libjpeg-turbo directly (filters/image_io.h); only
# the tests link imgcodecs, as an independent reference (test/CMakeLists.txt).
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d aruco)
find_package(PNG REQUIRED)
find_package(TIFF 4.5 REQUIRED)  # TIFFClientOpenExt and per-handle error handlers
find_package(JPEG REQUIRED)
find_package(liblzf REQUIRED)  # binary_compressed PCD (filters/src/lzf.cpp)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)

add_subdirectory(calib)
add_subdirectory(filters)
add_subdirectory(pipeline)
add_subdirectory(apps)

if(GANTRYCAL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()

# Installation: libraries, headers, the gantrycal tool and a CMake package, so another project
# can `find_package(gantrycal)` and link gantrycal::filters / gantrycal::calib.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS gantrycal_calib gantrycal_filters gantrycal_pipeline EXPORT gantrycalTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS gantrycal RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(layer calib filters pipeline)
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endforeach()
install(EXPORT gantrycalTargets NAMESPACE gantrycal:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gantrycal)
configure_package_config_file(cmake/gantrycalConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/gantrycalConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gantrycal)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/gantrycalConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/gantrycalConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/gantrycalConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gantrycal)
