# A plain PCL program that uses gantrycal's stages on its own clouds (docs/library.md).
cmake_minimum_required(VERSION 3.25)
project(gantrycal_library_example LANGUAGES C CXX)  # C: Debian's PCL config loads VTK, which needs MPI::MPI_C
set(CMAKE_CXX_STANDARD 17)
find_package(gantrycal 0.1 REQUIRED)
add_executable(calibrate_my_cell main.cpp)
target_link_libraries(calibrate_my_cell PRIVATE gantrycal::filters gantrycal::calib)
