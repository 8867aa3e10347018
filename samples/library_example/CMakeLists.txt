# A plain PCL program that uses gantrycal's stages on its own clouds (docs/library.md).
cmake_minimum_required(VERSION 3.25)
project(gantrycal_library_example LANGUAGES C CXX)  # C: Debian's pcl_io loads VTK, which needs MPI::MPI_C
set(CMAKE_CXX_STANDARD 17)
find_package(gantrycal 0.2 REQUIRED)
# This program reads and writes PCD with PCL's own io (gantrycal's targets do not link it).
find_package(PCL 1.12 REQUIRED COMPONENTS io)
add_executable(calibrate_my_cell main.cpp)
target_link_libraries(calibrate_my_cell PRIVATE gantrycal::filters gantrycal::calib pcl_io)
