#pragma once
// Is an organized cloud in its sensor's camera frame? (issue 25, "the sensor's frame is verified
// from the organized grid").
//
// In a camera frame (OpenCV's convention, docs/dataset-format.md "Frames and conventions") the
// point p = (x, y, z) seen at column u, row v lies on that pixel's ray through the centre:
//   u = fx * x_d + cx,  v = fy * y_d + cy,  (x_d, y_d) = distort(x / z, y / z),  z > 0,
// with fx, fy > 0: x grows with the columns, y with the rows (Hartley & Zisserman, "Multiple View
// Geometry", 2nd ed., eq. 6.1, with Brown's lens distortion). The fit below is that model made
// linear: with a = x / z, b = y / z and r2 = a^2 + b^2, each image coordinate is
//   u = c0 + c1 a + c2 b + c3 a^2 + c4 a b + c5 b^2 + (c6 a + c7 b) r2 + (c8 a + c9 b) r2^2
// (the linear part carries fx, fy and any swap or sign of the axes; the quadratic terms the
// tangential distortion, the r2 terms the radial one), solved by trimmed least squares. What the
// fit says:
// - its linear part [[c1, c2], [d1, d2]] and the sign of z give the signs of x and y against the
//   columns and rows: a mirrored axis (a left-handed frame), OpenGL's y up and z backwards, a
//   frame turned about the optical axis;
// - its residuals say whether the points lie on rays through one centre at all: a cloud already
//   moved into another frame (p' = R p + t) does not, unless the scene is a single plane, so it
//   leaves pixels of error where a camera-frame cloud leaves a fraction of one;
// - its principal point (c0, d0) lies near the image for a camera, far off for a cloud of one plane
//   moved into another frame.
#include <Eigen/Core>

#include <string>
#include <vector>

namespace gantrycal::calib {

/// A valid point of an organized cloud and its pixel: u its column, v its row.
struct GridPoint {
  double u = 0, v = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};

struct SensorFrameOptions {
  /// Fewer points (or all within a small patch of the image) and nothing is concluded.
  int min_points = 200;
  /// `max_residual_px`: the fit's residual that at most `residual_quantile` of the points may
  /// exceed before they are taken for not on the grid's rays through one centre. A camera-frame
  /// cloud of a real sensor leaves ~0.1 px (its floats' rounding) nearly everywhere; the model
  /// absorbs radial and tangential distortion. A quantile, not the median: a cloud moved into
  /// another frame fits well on the scene's main plane (a plane's points are always seen as from
  /// some centre) and shows the move on everything off that plane, which may be a minority.
  double max_residual_px = 2.0, residual_quantile = 0.9;
  /// `max_principal_point_outside`: how many image sizes outside the image the principal point
  /// may lie before the grid is taken for one not seen from its centre; `side_fraction`: the
  /// share of points with z > 0 (or z < 0) that decides on which side of the sensor the scene is.
  double max_principal_point_outside = 0.5, side_fraction = 0.9;
};

enum class SensorFrameFinding {
  camera,             ///< x along the columns, y along the rows, z > 0 in front: as expected
  undecided,          ///< too few points, or too close together, to say
  turned,             ///< a right-handed frame turned about the optical axis (90, 180 or 270 deg), z > 0
  mirrored,           ///< left-handed: one of x, y (or z) counts the other way
  opengl,             ///< x right, y up, z backwards (OpenGL's camera frame, right-handed)
  behind,             ///< right-handed, the scene at z < 0, not OpenGL's convention
  not_on_rays,        ///< the points do not lie on rays through one centre along the grid's pixels
  off_centre,         ///< a pinhole grid whose centre is far outside the image: not the sensor's own
};

/// "camera", "undecided", "turned", "mirrored", "opengl", "behind", "not_on_rays", "off_centre".
const char* sensorFrameFindingName(SensorFrameFinding finding);

struct SensorFrameResult {
  SensorFrameFinding finding = SensorFrameFinding::undecided;
  int points = 0;  ///< used in the fit
  /// The signs of the cloud's x, y, z against the camera's (columns, rows, forward): +1 or -1
  /// each; (+1, +1, +1) for a camera frame. Meaningful for camera, turned, mirrored, opengl, behind.
  Eigen::Vector3i axis_signs = Eigen::Vector3i::Ones();
  /// x grows along the rows and y along the columns (the axes swapped, a turn by 90 deg or a
  /// transposed grid).
  bool axes_swapped = false;
  double fx = 0, fy = 0;   ///< |focal lengths| of the fit, px
  double cx = 0, cy = 0;   ///< its principal point, px
  double median_residual_px = 0;
  double residual_quantile_px = 0;  ///< the residual at options.residual_quantile
  double z_median_mm = 0;  ///< the median z of the points
  double front_fraction = 0;  ///< of the points with z > 0
};

/// Fits the grid's pinhole model to `points` of a `width` x `height` grid and says what frame
/// the cloud is in (see the header comment).
SensorFrameResult checkSensorFrame(const std::vector<GridPoint>& points, int width, int height,
                                   const SensorFrameOptions& options = {});

}  // namespace gantrycal::calib
