#pragma once
// Setup shared by the stage tests (test/filters): running a stage on a synthetic capture
// (synthetic_board.h), on a photo without depth, or on a real capture of the real-data folder, and
// the first two stages chained as the runner chains them.
#include "synthetic_board.h"
#include "test_support.h"

#include <gantrycal/calib/board.h>
#include <gantrycal/filters/plane_segmentation.h>
#include <gantrycal/filters/marker_extraction.h>

#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <limits>
#include <string>

namespace gantrycal::test {

// ------------------------------------------------------------------------- synthetic captures

/// A scene as seen by a camera of `width` x `height` px, focal length `f_px`, principal point
/// (`cx`, `cy`); the rest as SyntheticScene has it.
inline SyntheticScene sceneWithCamera(int width, int height, double f_px, double cx, double cy) {
  SyntheticScene s;
  s.width = width;
  s.height = height;
  s.f_px = f_px;
  s.cx = cx;
  s.cy = cy;
  return s;
}

/// MarkerExtraction of `board` on a synthetic capture: its image, or `image` in its place.
inline filters::MarkerExtractionResult extractFrom(const SyntheticCapture& c, const calib::Board& board,
                                                   pcl::PointCloud<filters::PointMarker>& markers,
                                                   const cv::Mat& image = {}) {
  filters::MarkerExtraction<pcl::PointXYZ> ext;
  ext.setInputCloud(c.cloud);
  ext.setInputImage(image.empty() ? c.image : image);
  ext.setBoard(board);
  return ext.extract(markers);
}

// ------------------------------------------------------------------- photos and real captures

/// An organized cloud of NaN points, for photos without depth.
inline pcl::PointCloud<pcl::PointXYZ>::Ptr emptyCloud(int width, int height) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  return pcl::PointCloud<pcl::PointXYZ>::Ptr(new pcl::PointCloud<pcl::PointXYZ>(
      static_cast<std::uint32_t>(width), static_cast<std::uint32_t>(height), pcl::PointXYZ(nan, nan, nan)));
}

/// An image of the real-data folder (realDataDir()), as it is stored (any depth and channels);
/// fails the test when it cannot be read.
inline cv::Mat readRealImage(const std::filesystem::path& relative_path) {
  const auto path = realDataDir() / relative_path;
  const cv::Mat image = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  INFO(path.string());
  REQUIRE(!image.empty());
  return image;
}

/// MarkerExtraction of `board` on a photo without depth (a NaN cloud of the photo's size).
inline filters::MarkerExtractionResult extractFromPhoto(const cv::Mat& image, const calib::Board& board,
                                                        pcl::PointCloud<filters::PointMarker>& markers) {
  filters::MarkerExtraction<pcl::PointXYZ> ext;
  ext.setInputCloud(emptyCloud(image.cols, image.rows));
  ext.setInputImage(image);
  ext.setBoard(board);
  return ext.extract(markers);
}

/// The real structured-light captures (Open3DV eye-to-hand, realDataDir()/open3dv_eye_to_hand):
/// pos0, pos1, pos2, each an organized cloud NAME.pcd (mm) with its image NAME.bmp, white circles
/// on black.
namespace open3dv {
inline std::filesystem::path dir() { return realDataDir() / "open3dv_eye_to_hand"; }
/// The printed board: an 11 x 7 asymmetric circle grid, 40 mm between the circles of a row.
inline calib::Board board() { return calib::Board::asymmetricCircles(11, 7, 40.0); }
/// Minimum board size for the segmentation: the 11 x 7 grid spans 240 x 200 mm.
constexpr double kMinBoardSizeMm = 160.0;

/// The capture's cloud; fails the test when it cannot be read.
inline pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(const std::string& name) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr c(new pcl::PointCloud<pcl::PointXYZ>);
  const auto path = dir() / (name + ".pcd");
  INFO(path.string());
  REQUIRE(pcl::io::loadPCDFile<pcl::PointXYZ>(path.string(), *c) == 0);
  return c;
}
/// The capture's image; fails the test when it cannot be read.
inline cv::Mat image(const std::string& name) { return readRealImage(std::filesystem::path("open3dv_eye_to_hand") / (name + ".bmp")); }
}  // namespace open3dv

// ----------------------------------------------------------------- segment, then extract

/// PlaneSegmentation of `cloud` with its defaults; `min_board_size_mm` > 0 replaces the default
/// minimum board size.
inline filters::PlaneSegmentationResult segmentBoard(const pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud,
                                                     double min_board_size_mm = 0.0) {
  filters::PlaneSegmentation<pcl::PointXYZ> seg;
  seg.setInputCloud(cloud);
  if (min_board_size_mm > 0) seg.setMinBoardSizeMm(min_board_size_mm);
  return seg.segment();
}

struct SegmentedMarkers {
  filters::PlaneSegmentationResult plane;
  filters::MarkerExtractionResult found;
  pcl::PointCloud<filters::PointMarker>::Ptr markers{new pcl::PointCloud<filters::PointMarker>};
};

/// The first two stages chained as the runner chains them: the board's plane segmented, then the
/// markers of `board` extracted from `image` within the plane's region (`name` names the capture
/// in messages). Requires both stages to succeed.
inline SegmentedMarkers segmentThenExtract(const pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud, const cv::Mat& image,
                                           const calib::Board& board, const std::string& name,
                                           double min_board_size_mm = 0.0) {
  SegmentedMarkers s;
  s.plane = segmentBoard(cloud, min_board_size_mm);
  REQUIRE(s.plane.ok);
  filters::MarkerExtraction<pcl::PointXYZ> ext;
  ext.setInputCloud(cloud);
  ext.setInputImage(image);
  ext.setBoard(board);
  ext.setBoardRegion(s.plane.region_polygon);
  ext.setCaptureName(name);
  s.found = ext.extract(*s.markers);
  REQUIRE(s.found.ok);
  return s;
}

}  // namespace gantrycal::test
