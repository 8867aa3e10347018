# gantrycal::calib — pure maths on Eigen types (solvers, robust estimators, uncertainty).
# No PCL, OpenCV, I/O or logging here.
gantrycal_add_layer(calib)
target_link_libraries(gantrycal_calib PUBLIC Eigen3::Eigen PRIVATE Ceres::ceres)
# calib/src holds the families' sources (common/, eye_in_hand/, eye_to_hand/, c_axis/) and their internal
# headers, included by their folder: "common/geometry.h".
target_include_directories(gantrycal_calib PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
