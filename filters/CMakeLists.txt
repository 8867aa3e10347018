# gantrycal::filters — PCL-style stages on organized clouds (one header per stage, the
# implementation in impl/*.hpp, explicit instantiations for the common point types in src/).
gantrycal_add_layer(filters)
# PCL's and OpenCV's include folders and definitions come with their imported targets below
# (found again by the installed package's config on the user's machine), never as this build
# machine's paths or PCL's internal definitions in the exported interface (issue 27).
# Only the PCL modules used: pcl_common (clouds, PCLBase) and pcl_sample_consensus (RANSAC, the
# plane model). No pcl_io: the loader decodes and the writer writes PCD itself (LZF included), so
# a user of the installed package needs neither pcl_io nor the VTK it brings. No
# pcl_segmentation: nothing of it is used, and loading it costs every process ~35 ms of start-up
# (35 000 exported symbols to relocate; issue 17).
target_link_libraries(gantrycal_filters PUBLIC gantrycal::calib pcl_common pcl_sample_consensus ${OpenCV_LIBS})
# Image and depth-map files (image_io.h): the codec libraries themselves, not OpenCV's imgcodecs.
target_link_libraries(gantrycal_filters PRIVATE PNG::PNG TIFF::TIFF JPEG::JPEG)
# LZF of binary_compressed PCD: liblzf, the reference implementation (README: dependencies).
target_link_libraries(gantrycal_filters PRIVATE liblzf::liblzf)
