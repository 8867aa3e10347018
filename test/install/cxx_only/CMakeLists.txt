# A consumer of the installed package as CMake users write one: C++ only. find_package(gantrycal)
# must not need the C language (Debian's pcl_io -> VTK -> MPI::MPI_C does; the package asks only
# for the PCL modules its targets link). Built and run by ../check_install.sh.
cmake_minimum_required(VERSION 3.25)
project(gantrycal_cxx_consumer CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(gantrycal 0.2 REQUIRED)
add_executable(cxx_consumer main.cpp)
target_link_libraries(cxx_consumer PRIVATE gantrycal::pipeline gantrycal::filters gantrycal::calib)
