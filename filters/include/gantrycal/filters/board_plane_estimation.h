#pragma once
// Stage 3 of a capture: the board's plane, from the cloud at and around the markers found in the
// image.
//
// The seed paper fits the board plane to the board's points; which points are the board's is
// the hard part in a real scene, where the nearest or the largest plane in view is often a
// fixture, a door or the gantry's frame. The markers found in the image say where the board is,
// so the plane is taken from there: the board's area in the image is the markers' bounding box
// on the board (board frame, from calib::Board::position) grown by area_margin spacings and
// mapped into the image by the homography of the markers; its valid points are fitted robustly:
//  1. least median of squares (PCL's LeastMedianSquares, plane model) on an even subsample, which
//     needs no threshold and holds against up to half of the area's points being off the board
//     (holes that show the table, a clamp on the board's edge, flying pixels);
//  2. the noise measured from the residuals (1.4826 x their median absolute value, Rousseeuw &
//     Leroy 1987), the inlier band noise_sigmas times it (never below min_threshold_mm), a least-
//     squares refit on the inliers, repeated until the inliers settle; with the capture's image
//     (setInputImage) the noise is measured for each of the print's two shades (Otsu's split of
//     the area's intensities), and each point's band and weight (1 / sigma^2) follow its own
//     shade's: a dark square returns noisier, often biased depth (a time-of-flight sensor's at a
//     tilt by millimetres), which would otherwise tilt the plane;
//  3. the same fit on all the area's points, whose RMS distance is the board's own residual (the
//     band follows the noise, so the RMS is not bounded by a fixed threshold).
// A planar segment of the cloud (PlaneSegmentation) is then only a cross-check: the first segment
// that the board's points lie on (within the band) is named (result.segment).
//
// It also tells two ways a depth map can be read wrongly apart from a bent board: a depth map
// that holds the distance along each ray (range) read as z makes a flat board curved (each point
// too far by the factor sqrt(1 + x^2 + y^2), x and y its normalized image coordinates X/Z, Y/Z,
// which the cloud itself gives); the fit is repeated on the points divided (and multiplied) by
// that factor, and result.depth_reading says which reading makes the board flat.
//
// Usage:
//   gantrycal::filters::BoardPlaneEstimation<pcl::PointXYZ> est;
//   est.setInputCloud(cloud);               // organized, mm, NaN invalid
//   est.setInputMarkers(markers);           // from MarkerExtraction (u, v and the marker indices)
//   est.setBoard(board);
//   est.setInputImage(image);               // optional: each print shade with its own noise
//   const auto plane = est.estimate();      // plane.plane, plane.rms_mm, plane.noise_mm, ...
#include <gantrycal/calib/board.h>
#include <gantrycal/filters/plane_segmentation.h>
#include <gantrycal/filters/marker_point.h>

#include <pcl/PointIndices.h>
#include <pcl/pcl_base.h>
#include <pcl/point_cloud.h>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace gantrycal::filters {

/// How the depth values of the cloud read best (BoardPlaneEstimationResult::depth_reading).
enum class DepthReading {
  as_given,         ///< the board is flat as the cloud is (or the test could not tell)
  range_read_as_z,  ///< flat when each point is divided by sqrt(1 + x^2 + y^2): range stored, read as z
  z_read_as_range,  ///< flat when each point is multiplied by it: z stored, read as range
};
/// "as_given", "range_read_as_z", "z_read_as_range".
std::string_view toString(DepthReading reading);

struct BoardPlaneEstimationResult {
  bool ok = false;
  std::string message;  ///< empty when ok; otherwise what failed and what to do

  BoardPlane plane;
  double rms_mm = 0.0;        ///< RMS distance of the inliers to the plane: the board's own residual
  double noise_mm = 0.0;      ///< robust 1 sigma of the area's points about the plane (1.4826 x MAD)
  /// The board's band: max(min_threshold_mm, noise_sigmas x noise_mm); `inliers` and `rms_mm`
  /// are the points within it (what MarkerInterpolation tests a marker's surroundings against).
  /// The fit itself weighs and bands each print shade by its own noise (noise_by_shade_mm).
  double threshold_mm = 0.0;
  /// The robust 1 sigma of each shade's points (dark, light) about the plane when the image told
  /// them apart (`shades` 2); otherwise [0] is the noise of all and `shades` 1.
  double noise_by_shade_mm[2] = {0.0, 0.0};
  int shades = 1;
  /// The board's points: indices into the original organized grid (index = row * width + col).
  pcl::PointIndices inliers;
  /// The board's area in the image (px, x = column, y = row), a convex polygon, and its counts:
  /// pixels inside it, of them with a valid point, of those beyond the band (off the plane).
  std::vector<cv::Point2f> area_polygon;
  std::size_t area_pixels = 0;
  std::size_t area_points = 0;
  std::size_t off_plane_points = 0;
  /// Share of the board's area without depth (0 .. 1).
  double noDepthShare() const {
    return area_pixels ? 1.0 - static_cast<double>(area_points) / static_cast<double>(area_pixels) : 1.0;
  }

  /// The first of the planar segments given (setPlaneSegments) that the board's points lie on,
  /// -1 when none.
  int segment = -1;

  /// Which reading of the depth makes the board flattest, and the robust noise of the board in
  /// the other readings (0 when not computed).
  DepthReading depth_reading = DepthReading::as_given;
  double noise_range_read_as_z_mm = 0.0;
  double noise_z_read_as_range_mm = 0.0;

  explicit operator bool() const { return ok; }
};

/// The parameters of BoardPlaneEstimation that gantrycal's pipeline configures (its `plane`
/// stage; pipeline/config.h binds them to names). The in-class defaults are the stage's defaults.
struct BoardPlaneEstimationOptions {
  double area_margin = 0.5;       ///< setAreaMargin, marker spacings
  double noise_sigmas = 3.0;      ///< setNoiseSigmas
  double min_threshold_mm = 0.25; ///< setMinThresholdMm
  int min_points = 30;            ///< setMinPoints
};

template <typename PointT>
class BoardPlaneEstimation : public pcl::PCLBase<PointT> {
 public:
  using Ptr = std::shared_ptr<BoardPlaneEstimation<PointT>>;
  using ConstPtr = std::shared_ptr<const BoardPlaneEstimation<PointT>>;
  using PointCloud = pcl::PointCloud<PointT>;
  using MarkerCloud = pcl::PointCloud<PointMarker>;

  BoardPlaneEstimation() = default;

  const std::string& getClassName() const { return class_name_; }

  void setOptions(const BoardPlaneEstimationOptions& options) {
    area_margin_ = options.area_margin;
    noise_sigmas_ = options.noise_sigmas;
    min_threshold_mm_ = options.min_threshold_mm;
    min_points_ = options.min_points;
  }
  BoardPlaneEstimationOptions getOptions() const { return {area_margin_, noise_sigmas_, min_threshold_mm_, min_points_}; }

  /// The markers found in the image (MarkerExtraction's output: u, v and the marker indices).
  void setInputMarkers(const typename MarkerCloud::ConstPtr& markers) { markers_ = markers; }
  typename MarkerCloud::ConstPtr getInputMarkers() const { return markers_; }

  /// The capture's image, pixel-aligned with the cloud (optional): tells the print's two shades
  /// apart, so that each has its own noise, band and weight. Any of 1, 3 (BGR) or 4 channels.
  void setInputImage(const cv::Mat& image) { image_ = image; }
  const cv::Mat& getInputImage() const { return image_; }

  /// The board the markers belong to (their positions on it place the board's area).
  void setBoard(const calib::Board& board) { board_ = board; }
  const calib::Board& getBoard() const { return board_; }
  /// Asymmetric circle grids: the row shift the extraction reported (+1 or -1).
  void setRowShiftSign(int sign) { row_shift_sign_ = sign < 0 ? -1 : +1; }
  int getRowShiftSign() const { return row_shift_sign_; }

  /// How far the board's area reaches beyond the outer markers, in marker spacings (default 0.5:
  /// a chessboard's outer squares and a circle grid's usual margin reach at least that far).
  void setAreaMargin(double spacings) { area_margin_ = spacings; }
  double getAreaMargin() const { return area_margin_; }

  /// The inlier band in units of the measured noise (default 3).
  void setNoiseSigmas(double sigmas) { noise_sigmas_ = sigmas; }
  double getNoiseSigmas() const { return noise_sigmas_; }

  /// The band is never narrower than this, mm (default 0.25: quantised or noise-free depth).
  void setMinThresholdMm(double threshold_mm) { min_threshold_mm_ = threshold_mm; }
  double getMinThresholdMm() const { return min_threshold_mm_; }

  /// estimate() fails when the board's area has fewer valid points than this (default 30).
  void setMinPoints(int points) { min_points_ = points; }
  int getMinPoints() const { return min_points_; }

  /// Planar segments of the cloud (PlaneSegmentation) to cross-check the plane with (optional).
  void setPlaneSegments(const std::vector<BoardPlane>& segments) { segments_ = segments; }
  const std::vector<BoardPlane>& getPlaneSegments() const { return segments_; }

  /// Whether to test the other readings of the depth (result.depth_reading; default true).
  void setCheckDepthReading(bool check) { check_depth_reading_ = check; }
  bool getCheckDepthReading() const { return check_depth_reading_; }

  /// Fits the board's plane. Never throws for bad data; result.ok says whether it worked.
  BoardPlaneEstimationResult estimate();

 protected:
  using pcl::PCLBase<PointT>::input_;

  bool initCompute();
  BoardPlaneEstimationResult estimateImpl();
  /// The board's area in the image (convex, px); empty when the markers cannot place it.
  std::vector<cv::Point2f> boardArea() const;
  /// The valid points of the board's area (grid indices); sets the result's area fields.
  std::vector<int> areaPoints(BoardPlaneEstimationResult& result) const;

  std::string class_name_ = "BoardPlaneEstimation";
  std::string error_;
  typename MarkerCloud::ConstPtr markers_;
  cv::Mat image_;
  calib::Board board_;
  int row_shift_sign_ = +1;
  double area_margin_ = BoardPlaneEstimationOptions{}.area_margin;
  double noise_sigmas_ = BoardPlaneEstimationOptions{}.noise_sigmas;
  double min_threshold_mm_ = BoardPlaneEstimationOptions{}.min_threshold_mm;
  int min_points_ = BoardPlaneEstimationOptions{}.min_points;
  std::vector<BoardPlane> segments_;
  bool check_depth_reading_ = true;
};

/// The one way gantrycal sets up the stage (its runner, benchmarks and accuracy tests).
template <typename PointT>
void configure(BoardPlaneEstimation<PointT>& estimation, const BoardPlaneEstimationOptions& options,
               const calib::Board& board) {
  estimation.setBoard(board);
  estimation.setOptions(options);
}

}  // namespace gantrycal::filters
