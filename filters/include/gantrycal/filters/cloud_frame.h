#pragma once
// The frame of an organized cloud, checked against its grid (issue 25): gantrycal needs the
// sensor's camera frame (OpenCV's convention: x along the image's columns, y along its rows, z > 0
// in front, every point on its pixel's ray through the sensor's centre; docs/dataset-format.md,
// "Frames and conventions"). A cloud in another frame gives a calibration of that frame, and a
// mirrored one a calibration no rotation can describe, which the checks on the board's plane
// cannot see. loadCapture checks every PCD and PLY cloud (calib::checkSensorFrame on a sample of
// its grid) and converts a declared convention (`sensor.cloud_frame`).
#include <gantrycal/calib/common/sensor_frame.h>
#include <gantrycal/filters/cloud_frame_convention.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstddef>
#include <string>
#include <vector>

namespace gantrycal::filters {

/// `cloud` (organized) turned from `from` into the camera frame, in place.
void toCameraFrame(pcl::PointCloud<pcl::PointXYZ>& cloud, CloudFrame from);

/// Up to `max_points` valid points of the organized `cloud`, spread evenly over its grid, with
/// their pixels (u the column, v the row).
std::vector<calib::GridPoint> gridSample(const pcl::PointCloud<pcl::PointXYZ>& cloud, std::size_t max_points = 4096);

/// What calib::checkSensorFrame found for `cloud` and what the user is told.
struct CloudFrameCheck {
  calib::SensorFrameResult fit;
  /// Not the camera frame and nothing gantrycal can calibrate in (mirrored, behind the sensor, not
  /// on rays through one centre): what was seen and what to do, naming `file_name`. gantrycal
  /// refuses such a capture (exit 2).
  std::string problem;
  /// A right-handed frame turned about the optical axis: usable (the calibration is of that frame),
  /// but not the camera's; what was seen.
  std::string warning;
};

/// Checks the frame of the organized `cloud`, read from `file_name` (named in the messages).
CloudFrameCheck checkCloudFrame(const pcl::PointCloud<pcl::PointXYZ>& cloud, const std::string& file_name,
                                const calib::SensorFrameOptions& options = {});

}  // namespace gantrycal::filters
