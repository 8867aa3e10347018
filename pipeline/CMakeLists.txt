# gantrycal::pipeline — dataset model, configuration, simulator, runner and report writers.
# The only layer that reads configuration files.
file(GLOB GANTRYCAL_PIPELINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(gantrycal_pipeline ${GANTRYCAL_PIPELINE_SOURCES})
add_library(gantrycal::pipeline ALIAS gantrycal_pipeline)
set_target_properties(gantrycal_pipeline PROPERTIES EXPORT_NAME pipeline OUTPUT_NAME gantrycal_pipeline)
target_include_directories(gantrycal_pipeline PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(gantrycal_pipeline PUBLIC gantrycal::filters gantrycal::calib yaml-cpp
  PRIVATE spdlog::spdlog fmt::fmt)
gantrycal_warnings(gantrycal_pipeline)
