#pragma once
// Stage 1 of a capture: the planar segments of an organized cloud, ranked as candidates for
// where the board is.
//
// In a real scene the nearest or the largest plane in view is often not the board (a fixture,
// a clamp plate, a door, the gantry's frame), so this stage does not decide where the board is:
// the markers found in the image do (MarkerExtraction), and BoardPlaneEstimation fits the
// board's plane there. What this stage gives is a hint and a cross-check: the planar segments
// (PCL's sample consensus, RANSAC with the plane model, on the valid, non-flying points; each
// the largest connected piece of its plane, refit by least squares), up to max_planes of them,
// ranked as board candidates -- those large enough for the board (min_board_size_mm) first, the
// one in front of the most other planes first among them (a board stands on the table) -- with
// their regions in the image, where MarkerExtraction looks first (setBoardRegions) before it
// searches the whole image. The first candidate is also given as the result's plane, inliers and
// region (the board when the scene is simple: a board raised above a table and a sheet lying on
// it both come out first).
//
// Coarse to fine: on a large grid the planes are searched among the points of every 4th row and
// column (from 1 MP: 80 000 points at 1280 x 1024, 310 000 at 2448 x 2048, more than the RANSAC's
// 10 000 samples); the first candidate found there is then refit on the full grid, inside the cells its
// coarse points cover grown by one cell. The first candidate's inliers, plane and region come from
// the full grid, so they are what a search on the full grid finds, for a fraction of its time and
// memory; the other candidates are as the coarse search found them.
//
// Usage (as PCL's SACSegmentation):
//   gantrycal::filters::PlaneSegmentation<pcl::PointXYZ> seg;
//   seg.setInputCloud(cloud);              // organized, mm, NaN invalid
//   seg.setDistanceThresholdMm(1.0);
//   const auto result = seg.segment();
//
// or, with the parameters gantrycal's pipeline sets (its `segment` stage) and the minimum board
// size derived from the board: configure(seg, PlaneSegmentationOptions{}, board).
//   if (!result) { /* result.message says what failed */ }
//   for (const auto& c : result.candidates) { /* c.plane, c.region_polygon, ... */ }
#include <gantrycal/calib/board.h>

#include <pcl/pcl_base.h>
#include <pcl/PointIndices.h>
#include <pcl/point_cloud.h>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace gantrycal::filters {
namespace detail {
struct PlaneSegment;  // a planar segment of the search (impl/plane_segmentation.hpp)
}  // namespace detail

/// A plane in the sensor frame: normal . p + offset_mm = 0 for points p on it (mm). The unit
/// normal points towards the sensor's origin, so offset_mm > 0 is the origin's distance to it.
struct BoardPlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset_mm = 0.0;

  /// Signed distance of p to the plane, mm (positive on the sensor's side).
  double signedDistanceMm(const Eigen::Vector3d& p) const { return normal.dot(p) + offset_mm; }
  /// (a, b, c, d) as in pcl::ModelCoefficients of a SACMODEL_PLANE.
  Eigen::Vector4d coefficients() const { return {normal.x(), normal.y(), normal.z(), offset_mm}; }
};

/// One planar segment of the cloud, as a candidate for the board.
struct PlaneCandidate {
  BoardPlane plane;
  double rms_mm = 0.0;          ///< RMS distance of its points to the plane
  std::size_t points = 0;       ///< its points (on the search grid: every search_stride-th row and column)
  double minor_side_mm = 0.0;   ///< the side of the rectangle its points cover, the shorter one
  bool large_enough = false;    ///< minor_side_mm >= the minimum board size
  int planes_behind = 0;        ///< other segments it lies in front of (towards the sensor)
  std::vector<cv::Point2f> region_polygon;  ///< its points' convex hull in the image, px
};

struct PlaneSegmentationResult {
  bool ok = false;
  std::string message;  ///< empty when ok; otherwise what failed and what to do

  /// Every planar segment found, ranked as board candidates (large enough first, then in front
  /// of the most other planes, then the most points). The first is what `plane`, `inliers`,
  /// `rms_mm` and `region_*` describe (refit on the full grid); ok needs it to be large enough.
  std::vector<PlaneCandidate> candidates;
  /// The candidates' regions in rank order (for MarkerExtraction::setBoardRegions).
  std::vector<std::vector<cv::Point2f>> regions() const {
    std::vector<std::vector<cv::Point2f>> out;
    for (const auto& c : candidates) out.push_back(c.region_polygon);
    return out;
  }
  /// The candidates' planes in rank order (for BoardPlaneEstimation::setPlaneSegments).
  std::vector<BoardPlane> planes() const {
    std::vector<BoardPlane> out;
    for (const auto& c : candidates) out.push_back(c.plane);
    return out;
  }

  BoardPlane plane;
  /// The board's points: indices into the original organized grid (index = row * width + col).
  pcl::PointIndices inliers;
  double rms_mm = 0.0;  ///< RMS distance of the inliers to the fitted plane
  /// Board region in the image: CV_8UC1, height x width of the cloud, 255 inside (the filled
  /// convex hull of the board's points), and that hull as a polygon (px, x = column, y = row).
  cv::Mat region_mask;
  std::vector<cv::Point2f> region_polygon;
  /// Valid, non-flying points the plane search started from (on its coarse grid: every
  /// search_stride-th row and column), and the board's on the full grid inside its region.
  std::size_t candidate_points = 0;
  std::size_t board_candidate_points = 0;
  int search_stride = 1;  ///< px, see PlaneSegmentation::setSearchStridePx
  int planes_examined = 0;

  explicit operator bool() const { return ok; }
};

/// The parameters of PlaneSegmentation that gantrycal's pipeline configures (its `segment`
/// stage; pipeline/config.h binds them to names). The in-class defaults are the pipeline's: the
/// stage's own but for full_grid_refit (a PlaneSegmentation made alone refits on the full grid).
struct PlaneSegmentationOptions {
  double distance_threshold_mm = 1.0;  ///< setDistanceThresholdMm
  int max_iterations = 1000;           ///< setMaxIterations
  double max_depth_jump_mm = 5.0;      ///< setMaxDepthJumpMm
  int max_planes = 3;                  ///< setMaxPlanes
  /// setMinBoardSizeMm; 0 in configure(): derived from the board (minBoardSizeMm()).
  double min_board_size_mm = 0.0;
  /// setFullGridRefit: false in the pipeline, whose segments are only where the markers are
  /// looked for first (the board's plane is BoardPlaneEstimation's).
  bool full_grid_refit = false;

  /// min_board_size_mm when it is set (> 0), otherwise 0.8 x the smaller extent of the board's
  /// marker grid (calib::Board::gridExtentMm()): a board seen whole is at least that large, and
  /// planar clutter such as box tops is smaller.
  double minBoardSizeMm(const calib::Board& board) const {
    return min_board_size_mm > 0 ? min_board_size_mm : 0.8 * board.gridExtentMm().minCoeff();
  }
};

template <typename PointT>
class PlaneSegmentation : public pcl::PCLBase<PointT> {
 public:
  using Ptr = std::shared_ptr<PlaneSegmentation<PointT>>;
  using ConstPtr = std::shared_ptr<const PlaneSegmentation<PointT>>;
  using PointCloud = pcl::PointCloud<PointT>;
  using PointCloudConstPtr = typename PointCloud::ConstPtr;

  PlaneSegmentation() = default;

  const std::string& getClassName() const { return class_name_; }

  /// Sets every parameter of `options` as it is (min_board_size_mm 0: any size; configure()
  /// derives it from the board instead).
  void setOptions(const PlaneSegmentationOptions& options) {
    threshold_mm_ = options.distance_threshold_mm;
    max_iterations_ = options.max_iterations;
    max_depth_jump_mm_ = options.max_depth_jump_mm;
    max_planes_ = options.max_planes;
    min_board_size_mm_ = options.min_board_size_mm;
    full_grid_refit_ = options.full_grid_refit;
  }
  PlaneSegmentationOptions getOptions() const {
    return {threshold_mm_, max_iterations_, max_depth_jump_mm_, max_planes_, min_board_size_mm_, full_grid_refit_};
  }

  /// RANSAC inlier band and the band of the refit, mm (default 1.0). A few sigma of the depth
  /// noise: larger lets flying pixels in, smaller drops good points of a noisy sensor.
  void setDistanceThresholdMm(double threshold_mm) { threshold_mm_ = threshold_mm; }
  double getDistanceThresholdMm() const { return threshold_mm_; }

  /// RANSAC iterations per plane (default 1000; RANSAC stops earlier once confident).
  void setMaxIterations(int iterations) { max_iterations_ = iterations; }
  int getMaxIterations() const { return max_iterations_; }

  /// Points whose depth differs from a 4-neighbour by more than this are flying pixels (mixed
  /// depth at an edge) and are left out, mm (default 5.0; <= 0 disables the test).
  void setMaxDepthJumpMm(double jump_mm) { max_depth_jump_mm_ = jump_mm; }
  double getMaxDepthJumpMm() const { return max_depth_jump_mm_; }

  /// Planar segments searched for (default 3).
  void setMaxPlanes(int planes) { max_planes_ = planes; }
  int getMaxPlanes() const { return max_planes_; }

  /// A plane segment with fewer points is not the board (default 500).
  void setMinInliers(std::size_t points) { min_inliers_ = points; }
  std::size_t getMinInliers() const { return min_inliers_; }

  /// The board's smaller side is at least this long, mm (default 0: any size). Set it from the
  /// board (e.g. 0.8 x the marker grid's smaller extent) to keep small planar clutter out.
  void setMinBoardSizeMm(double size_mm) { min_board_size_mm_ = size_mm; }
  double getMinBoardSizeMm() const { return min_board_size_mm_; }

  /// Cell of the grid on which inliers are grouped into connected regions, px (default 8):
  /// holes and gaps narrower than a cell do not split the board.
  void setRegionCellPx(int cell_px) { region_cell_px_ = cell_px; }
  int getRegionCellPx() const { return region_cell_px_; }

  /// RANSAC samples from at most this many points, spread evenly over the candidates (default
  /// 10000: a plane of the 500 points a segment needs keeps a few dozen of them even in a
  /// 5 MP grid, and each RANSAC iteration costs a fourth of 40000's, which noisy time-of-flight
  /// clouds, where it rarely stops early, pay 1000 times); the inliers and the refit always use
  /// all of them.
  void setMaxSamplePoints(std::size_t points) { max_sample_points_ = points; }
  std::size_t getMaxSamplePoints() const { return max_sample_points_; }

  /// Stride of the coarse grid on which the planes are searched, px (default 0: automatic, 1
  /// below 1 MP, 4 from 1 MP; at most the region cell). 1 searches the full grid. The
  /// board's inliers, plane and region always come from the full grid.
  void setSearchStridePx(int stride_px) { search_stride_px_ = stride_px; }
  int getSearchStridePx() const { return search_stride_px_; }
  /// The stride segment() uses on the input cloud (the automatic choice when it is 0).
  int searchStride() const;

  /// Refit the first candidate on the full grid when the search ran on a coarse one (default
  /// true). false: every candidate as the coarse search found it (its inliers on every
  /// search_stride-th row and column), for a fraction of the time -- enough where the segments
  /// are only where to look first (gantrycal's pipeline, PlaneSegmentationOptions::full_grid_refit).
  void setFullGridRefit(bool refit) { full_grid_refit_ = refit; }
  bool getFullGridRefit() const { return full_grid_refit_; }

  /// Finds the planar segments and ranks them. Never throws for bad data; result.ok says whether
  /// a candidate large enough for the board was found.
  PlaneSegmentationResult segment();

 protected:
  using pcl::PCLBase<PointT>::input_;
  using pcl::PCLBase<PointT>::indices_;

  /// PCLBase::initCompute, and refuses an unorganized or empty cloud (message in error_).
  bool initCompute();
  PlaneSegmentationResult segmentImpl();

  /// Fewest points of a plane segment (and of the candidates) on a grid of stride s:
  /// min_inliers_ / s^2, at least 3.
  std::size_t minSegmentPoints(int stride = 1) const {
    const auto s2 = static_cast<std::size_t>(stride) * static_cast<std::size_t>(stride);
    return std::max<std::size_t>((min_inliers_ + s2 - 1) / s2, 3);
  }
  /// Valid points of the indices without flying pixels (4-neighbours on the full grid), on
  /// every stride-th row and column; with `cells` (CV_8UC1, one per region cell, 0 outside)
  /// only inside the cells set.
  std::vector<int> candidatePoints(int stride, const cv::Mat& cells = cv::Mat()) const;
  /// Up to max_planes_ planar segments among the candidates (points of a grid of `stride`),
  /// each counted in planes_examined.
  std::vector<detail::PlaneSegment> findPlaneSegments(const std::vector<int>& candidates, int stride,
                                                      int& planes_examined) const;
  /// RANSAC plane among `remaining` (an even subsample of it); false when none is found.
  bool ransacPlane(const std::vector<int>& remaining, BoardPlane& plane) const;
  /// The largest connected piece of the RANSAC plane, refit by least squares; marks the points
  /// the plane takes from the search in `taken` (one byte per point of the grid) unless it is
  /// null. False when the piece is not a usable segment.
  bool refinePlaneSegment(const std::vector<int>& candidates, const std::vector<int>& remaining,
                          const BoardPlane& plane, int stride, std::vector<std::uint8_t>* taken,
                          detail::PlaneSegment& segment) const;
  /// The segments' indices ranked as board candidates (large enough first, then in front of
  /// the most other planes, then the most points); `planes_behind` receives each one's count.
  std::vector<std::size_t> rankCandidates(const std::vector<detail::PlaneSegment>& segments,
                                          std::vector<int>& planes_behind) const;

  std::string class_name_ = "PlaneSegmentation";
  std::string error_;
  double threshold_mm_ = PlaneSegmentationOptions{}.distance_threshold_mm;
  int max_iterations_ = PlaneSegmentationOptions{}.max_iterations;
  double max_depth_jump_mm_ = PlaneSegmentationOptions{}.max_depth_jump_mm;
  int max_planes_ = PlaneSegmentationOptions{}.max_planes;
  std::size_t min_inliers_ = 500;
  double min_board_size_mm_ = PlaneSegmentationOptions{}.min_board_size_mm;
  int region_cell_px_ = 8;
  std::size_t max_sample_points_ = 10000;
  int search_stride_px_ = 0;
  bool full_grid_refit_ = true;
  bool all_points_ = true;  ///< no indices given: every point of the grid (initCompute)
};

/// The one way gantrycal sets up the stage (its runner, benchmarks and accuracy tests): `options`
/// with the minimum board size derived from `board` when it is 0.
template <typename PointT>
void configure(PlaneSegmentation<PointT>& segmentation, const PlaneSegmentationOptions& options,
               const calib::Board& board) {
  PlaneSegmentationOptions resolved = options;
  resolved.min_board_size_mm = options.minBoardSizeMm(board);
  segmentation.setOptions(resolved);
}

}  // namespace gantrycal::filters
