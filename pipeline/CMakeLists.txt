# gantrycal::pipeline — dataset model, configuration, simulator, runner and report writers.
# The only layer that reads configuration files.
gantrycal_add_layer(pipeline)
target_link_libraries(gantrycal_pipeline PUBLIC gantrycal::filters gantrycal::calib yaml-cpp
  PRIVATE spdlog::spdlog fmt::fmt)
