#pragma once
// Stage 3 of a capture: each marker's 3D position in the sensor frame from its sub-pixel image
// position and the organized cloud.
//
// - area_ratio (the seed paper's step): the marker's point is the area-weighted (bilinear)
//   combination of the four organized points around its sub-pixel position; each of them is
//   weighted by the area of the sub-rectangle opposite to it. A NaN among the four makes the
//   marker unusable (status nan_neighbour). The depth noise of those four points goes into the
//   result nearly undiminished.
// - ray_plane (ours, the default): the marker's point is where its viewing ray meets the fitted
//   board plane (PlaneSegmentation). The ray is modelled from the valid organized points around
//   the marker, without intrinsics: a sensor writes each point on its pixel's ray through the
//   sensor origin, so the normalized coordinates X/Z and Y/Z of the points are (for a pinhole,
//   exactly) affine in the pixel position (u, v); a least-squares affine fit over a disc of
//   valid points gives the ray at the sub-pixel position. Depth noise, which moves points along
//   their rays, does not enter the ray, and the plane averages it over the whole board; NaN
//   holes only shrink the disc (it grows up to setMaxRayRadiusPx to find enough points).
//
// Either way a marker is measured only where the cloud around it is the board's: with a plane
// tolerance set (setPlaneToleranceMm, e.g. BoardPlaneEstimation's inlier band), a marker whose
// organized points lie off the board's plane by more than it (the median distance of the disc's
// points for ray_plane, the interpolated point's own for area_ratio) is left out with status
// off_plane and counted, never measured on another surface.
//
// Usage:
//   gantrycal::filters::MarkerInterpolation<pcl::PointXYZ> interp;
//   interp.setInputCloud(cloud);
//   interp.setInputMarkers(markers);               // from MarkerExtraction
//   interp.setBoardPlane(plane.plane);             // BoardPlaneEstimation's; needed by ray_plane
//   interp.setPlaneToleranceMm(plane.threshold_mm); // optional: leave out markers off the plane
//   pcl::PointCloud<gantrycal::filters::PointMarker> measured;
//   const auto result = interp.compute(measured);  // x y z (mm), weight, status per marker
#include <gantrycal/filters/plane_segmentation.h>
#include <gantrycal/filters/marker_point.h>

#include <pcl/pcl_base.h>
#include <pcl/point_cloud.h>

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gantrycal::filters {

enum class InterpolationMethod { area_ratio, ray_plane };
std::string_view toString(InterpolationMethod method);

struct MarkerInterpolationResult {
  bool ok = false;
  std::string message;  ///< empty when ok; otherwise what failed and what to do
  int markers_in = 0;
  int markers_valid = 0;
  int markers_off_plane = 0;  ///< left out because the cloud around them is off the plane
  /// One line per unusable marker: "marker [3, 4] at (512.30, 400.10) px: nan_neighbour: ...".
  std::vector<std::string> unusable;

  explicit operator bool() const { return ok; }
};

/// The parameters of MarkerInterpolation that gantrycal's pipeline configures (its `interpolate`
/// stage; pipeline/config.h binds them to names). The in-class defaults are the stage's defaults.
struct MarkerInterpolationOptions {
  InterpolationMethod method = InterpolationMethod::ray_plane;  ///< setMethod
  double ray_radius_px = 8.0;                                   ///< setRayRadiusPx
  double max_ray_radius_px = 24.0;                              ///< setMaxRayRadiusPx
  int min_ray_points = 12;                                      ///< setMinRayPoints
};

template <typename PointT>
class MarkerInterpolation : public pcl::PCLBase<PointT> {
 public:
  using Ptr = std::shared_ptr<MarkerInterpolation<PointT>>;
  using ConstPtr = std::shared_ptr<const MarkerInterpolation<PointT>>;
  using PointCloud = pcl::PointCloud<PointT>;
  using MarkerCloud = pcl::PointCloud<PointMarker>;

  MarkerInterpolation() = default;

  const std::string& getClassName() const { return class_name_; }

  void setOptions(const MarkerInterpolationOptions& options) {
    method_ = options.method;
    ray_radius_px_ = options.ray_radius_px;
    max_ray_radius_px_ = options.max_ray_radius_px;
    min_ray_points_ = options.min_ray_points;
  }
  MarkerInterpolationOptions getOptions() const {
    return {method_, ray_radius_px_, max_ray_radius_px_, min_ray_points_};
  }

  /// The markers found in the image (u, v and their indices are used).
  void setInputMarkers(const typename MarkerCloud::ConstPtr& markers) { markers_ = markers; }
  typename MarkerCloud::ConstPtr getInputMarkers() const { return markers_; }

  void setMethod(InterpolationMethod method) { method_ = method; }
  InterpolationMethod getMethod() const { return method_; }

  /// The board plane (BoardPlaneEstimationResult::plane); required by ray_plane.
  void setBoardPlane(const BoardPlane& plane) { plane_ = plane; }
  const std::optional<BoardPlane>& getBoardPlane() const { return plane_; }

  /// A marker whose surrounding points lie farther than this from the board plane is left out
  /// (status off_plane), mm; 0 (the default): no such test. Needs the board plane.
  void setPlaneToleranceMm(double tolerance_mm) { plane_tolerance_mm_ = tolerance_mm; }
  double getPlaneToleranceMm() const { return plane_tolerance_mm_; }

  /// ray_plane: radius of the disc of organized points the ray is fitted to, px (default 8), and
  /// the largest radius it grows to when holes leave fewer than min_ray_points (default 24, 12).
  void setRayRadiusPx(double radius_px) { ray_radius_px_ = radius_px; }
  double getRayRadiusPx() const { return ray_radius_px_; }
  void setMaxRayRadiusPx(double radius_px) { max_ray_radius_px_ = radius_px; }
  double getMaxRayRadiusPx() const { return max_ray_radius_px_; }
  void setMinRayPoints(int points) { min_ray_points_ = points; }
  int getMinRayPoints() const { return min_ray_points_; }

  /// compute() fails when fewer markers than this are usable (default 1).
  void setMinValidMarkers(int markers) { min_valid_markers_ = markers; }
  int getMinValidMarkers() const { return min_valid_markers_; }

  /// `output`: one point per input marker, in the input's order, with x y z (mm), weight and
  /// status filled in. Never throws for bad data; result.ok says whether it worked.
  MarkerInterpolationResult compute(MarkerCloud& output);

 protected:
  using pcl::PCLBase<PointT>::input_;

  bool initCompute();
  MarkerStatus areaRatio(float u, float v, Eigen::Vector3d& p) const;
  MarkerStatus rayPlane(float u, float v, Eigen::Vector3d& p, int& points_used) const;
  /// off_plane when the tolerance is set and `distance_mm` exceeds it, else ok.
  MarkerStatus onPlane(double distance_mm) const;

  std::string class_name_ = "MarkerInterpolation";
  std::string error_;
  typename MarkerCloud::ConstPtr markers_;
  InterpolationMethod method_ = MarkerInterpolationOptions{}.method;
  std::optional<BoardPlane> plane_;
  double plane_tolerance_mm_ = 0.0;
  double ray_radius_px_ = MarkerInterpolationOptions{}.ray_radius_px;
  double max_ray_radius_px_ = MarkerInterpolationOptions{}.max_ray_radius_px;
  int min_ray_points_ = MarkerInterpolationOptions{}.min_ray_points;
  int min_valid_markers_ = 1;
};

/// The one way gantrycal sets up the stage (its runner, benchmarks and accuracy tests).
template <typename PointT>
void configure(MarkerInterpolation<PointT>& interpolation, const MarkerInterpolationOptions& options) {
  interpolation.setOptions(options);
}

}  // namespace gantrycal::filters
