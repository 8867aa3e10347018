#pragma once
// Depth maps with intrinsics (docs/dataset-format.md, "Other capture formats": a depth map with
// intrinsics): a 16-bit or 32-bit float image of z along the optical axis (or of the range along
// each pixel's ray, DepthKind::range), turned into an organized cloud with the OpenCV pinhole +
// distortion model (pixel centres at integer coordinates). For users' own PCL code as well as for
// loadCapture().
#include <gantrycal/filters/depth_intrinsics.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <opencv2/core/mat.hpp>

#include <array>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gantrycal::filters {

/// The undistorted rays of one pixel grid, computed once (cv::undistortPoints over the whole
/// grid) and reused for every depth map of that grid: point(u, v) = z * (rx, ry, 1), or for a
/// range map (DepthKind::range) value * (rx, ry, 1) / |(rx, ry, 1)|, the unit ray kept per pixel
/// so that a range map costs no more per point than a z map.
class DepthBackProjector {
 public:
  /// Throws std::invalid_argument when intrinsics.problem() is not empty or the size is not positive.
  DepthBackProjector(const DepthIntrinsics& intrinsics, int width, int height, DepthKind kind = DepthKind::z);

  /// `depth` (CV_16UC1, CV_32FC1 or CV_64FC1, this grid's size) times `mm_per_unit` into `out`
  /// (organized, mm, NaN for 0, negative or non-finite values). Returns the number of valid
  /// points. Throws std::invalid_argument for another size or type.
  std::size_t project(const cv::Mat& depth, double mm_per_unit, pcl::PointCloud<pcl::PointXYZ>& out) const;

  int width() const { return width_; }
  int height() const { return height_; }
  const DepthIntrinsics& intrinsics() const { return intrinsics_; }
  DepthKind kind() const { return kind_; }

 private:
  DepthIntrinsics intrinsics_;
  int width_ = 0, height_ = 0;
  DepthKind kind_ = DepthKind::z;
  // Per pixel, row order: z: rx, ry (the ray's z is 1); range: the unit ray rx, ry, 1 over |ray|.
  std::vector<float> rays_;
};

/// The depth map `depth` (CV_16UC1, CV_32FC1 or CV_64FC1: z along the optical axis, or with
/// DepthKind::range the distance along each pixel's ray; `mm_per_unit` mm per stored value, 0 or
/// NaN for a hole) as an organized cloud in mm, NaN for holes. The rays of the last grid used are
/// kept, so a series of captures of one sensor pays for them once. Throws std::invalid_argument
/// for unusable intrinsics, mm_per_unit <= 0 or another image type.
pcl::PointCloud<pcl::PointXYZ>::Ptr depthToOrganizedCloud(const cv::Mat& depth, const DepthIntrinsics& intrinsics,
                                                           double mm_per_unit, DepthKind kind = DepthKind::z);

/// Reads a depth map file: 16-bit PNG or TIFF (CV_16UC1) or 32-bit float TIFF (CV_32FC1); throws
/// CaptureLoadError naming the file for anything else (8-bit, colour, unreadable).
cv::Mat readDepthMap(const std::filesystem::path& file);

}  // namespace gantrycal::filters
