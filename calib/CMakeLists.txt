# gantrycal::calib — pure maths on Eigen types (solvers, robust estimators, uncertainty).
# No PCL, OpenCV, I/O or logging here.
file(GLOB GANTRYCAL_CALIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(gantrycal_calib ${GANTRYCAL_CALIB_SOURCES})
add_library(gantrycal::calib ALIAS gantrycal_calib)
set_target_properties(gantrycal_calib PROPERTIES EXPORT_NAME calib OUTPUT_NAME gantrycal_calib)
target_include_directories(gantrycal_calib PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(gantrycal_calib PUBLIC Eigen3::Eigen PRIVATE Ceres::ceres)
gantrycal_warnings(gantrycal_calib)
