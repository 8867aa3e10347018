# The gantrycal command-line tool: thin mains over gantrycal::pipeline.
file(GLOB GANTRYCAL_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(gantrycal ${GANTRYCAL_APP_SOURCES})
target_link_libraries(gantrycal PRIVATE gantrycal::pipeline CLI11::CLI11 spdlog::spdlog fmt::fmt)
# --version says the project's own version, never a copy of it.
target_compile_definitions(gantrycal PRIVATE GANTRYCAL_VERSION="${PROJECT_VERSION}")
gantrycal_warnings(gantrycal)
