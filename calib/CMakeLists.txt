# gantrycal::calib — pure maths on Eigen types (solvers, robust estimators, uncertainty).
# No PCL, OpenCV, I/O or logging here.
gantrycal_add_layer(calib)
target_link_libraries(gantrycal_calib PUBLIC Eigen3::Eigen PRIVATE Ceres::ceres)
