# gantrycal::filters — PCL-style stages on organized clouds (one header per stage, the
# implementation in impl/*.hpp, explicit instantiations for the common point types in src/).
gantrycal_add_layer(filters)
target_include_directories(gantrycal_filters SYSTEM PUBLIC ${PCL_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(gantrycal_filters PUBLIC ${PCL_DEFINITIONS})
# Only the PCL modules used (PCL_LIBRARIES would also link VTK, OpenNI and Qt); no pcl_io: the
# loader decodes and the writer writes PCD itself (LZF included), so a user of the installed
# package needs neither pcl_io nor the VTK it brings.
target_link_libraries(gantrycal_filters PUBLIC gantrycal::calib
  pcl_common pcl_sample_consensus pcl_segmentation pcl_search pcl_kdtree ${OpenCV_LIBS})
