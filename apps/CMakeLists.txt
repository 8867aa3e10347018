# The gantrycal command-line tool: thin mains over gantrycal::pipeline.
file(GLOB GANTRYCAL_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(gantrycal ${GANTRYCAL_APP_SOURCES})
target_link_libraries(gantrycal PRIVATE gantrycal::pipeline CLI11::CLI11 spdlog::spdlog fmt::fmt)
# pcl_io (and the ~67 VTK libraries it loads at start-up) only for cmd_locate.cpp's
# pcl::io::savePCDFileBinary; gantrycal::filters::savePcd (filters/pcd_writer.h) writes the same
# file without it, and once cmd_locate uses it this line goes (issue 17, start-up).
target_link_libraries(gantrycal PRIVATE pcl_io)
gantrycal_warnings(gantrycal)
