# gantrycal::filters — PCL-style stages on organized clouds (one header per stage, the
# implementation in impl/*.hpp, explicit instantiations for the common point types in src/).
file(GLOB GANTRYCAL_FILTERS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(gantrycal_filters ${GANTRYCAL_FILTERS_SOURCES})
add_library(gantrycal::filters ALIAS gantrycal_filters)
set_target_properties(gantrycal_filters PROPERTIES EXPORT_NAME filters OUTPUT_NAME gantrycal_filters)
target_include_directories(gantrycal_filters PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_include_directories(gantrycal_filters SYSTEM PUBLIC ${PCL_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(gantrycal_filters PUBLIC ${PCL_DEFINITIONS})
# Only the PCL modules used (PCL_LIBRARIES would also link VTK, OpenNI and Qt).
target_link_libraries(gantrycal_filters PUBLIC gantrycal::calib
  pcl_common pcl_io pcl_sample_consensus pcl_segmentation pcl_search pcl_kdtree ${OpenCV_LIBS})
gantrycal_warnings(gantrycal_filters)
