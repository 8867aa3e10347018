# gantrycal::pipeline — dataset model, configuration, simulator, runner and report writers.
# The only layer that reads configuration files.
gantrycal_add_layer(pipeline)
target_link_libraries(gantrycal_pipeline PUBLIC gantrycal::filters gantrycal::calib yaml-cpp
  PRIVATE spdlog::spdlog fmt::fmt)
# report.html's stylesheet, kept as CSS in src/report.css and compiled in as kReportCss
# (report_html.cpp); regenerated whenever the .css changes.
gantrycal_embed_stylesheet(gantrycal_pipeline ${CMAKE_CURRENT_SOURCE_DIR}/src/report.css gantrycal::pipeline::kReportCss)
