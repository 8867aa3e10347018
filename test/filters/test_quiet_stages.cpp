// The stages never write to the console (issue 27): a degenerate cloud (one row, every point the
// same, no valid point) gave an integrator's program a thousand lines of PCL's sample consensus
// warnings. Each stage holds PCL's verbosity down for its call and restores it.
#include <gantrycal/filters/board_plane_estimation.h>
#include <gantrycal/filters/marker_extraction.h>
#include <gantrycal/filters/marker_interpolation.h>
#include <gantrycal/filters/plane_segmentation.h>

#include <catch2/catch.hpp>
#include <opencv2/core.hpp>
#include <pcl/console/print.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_plane.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <string>

#include <unistd.h>

using namespace gantrycal;

namespace {

/// What `body` writes to the process's stdout and stderr (file descriptors 1 and 2, where PCL's
/// console prints), read back from a temporary file.
std::string consoleOutputOf(const std::function<void()>& body) {
  std::fflush(stdout);
  std::fflush(stderr);
  char name[] = "/tmp/gantrycal_console_XXXXXX";
  const int fd = ::mkstemp(name);
  REQUIRE(fd >= 0);
  const int out = ::dup(1), err = ::dup(2);
  ::dup2(fd, 1);
  ::dup2(fd, 2);
  body();
  std::fflush(stdout);
  std::fflush(stderr);
  ::dup2(out, 1);
  ::dup2(err, 2);
  ::close(out);
  ::close(err);
  ::close(fd);
  std::ifstream in(name);
  std::stringstream text;
  text << in.rdbuf();
  std::remove(name);
  return text.str();
}

pcl::PointCloud<pcl::PointXYZ>::Ptr grid(int width, int height, const pcl::PointXYZ& p) {
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(width, height, p);
  cloud->is_dense = false;
  return cloud;
}

pcl::PointCloud<filters::PointMarker>::Ptr someMarkers(const calib::Board& board) {
  auto markers = pcl::make_shared<pcl::PointCloud<filters::PointMarker>>();
  for (int i = 0; i < board.markerCount(); ++i) {
    filters::PointMarker m;
    m.u = 10.0f + 2.0f * static_cast<float>(board.marker(i).col);
    m.v = 10.0f + 2.0f * static_cast<float>(board.marker(i).row);
    m.row = board.marker(i).row;
    m.col = board.marker(i).col;
    m.id = i;
    markers->push_back(m);
  }
  return markers;
}

}  // namespace

TEST_CASE("stages: silent on degenerate clouds, and PCL's verbosity restored", "[filters][console]") {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const calib::Board board = calib::Board::chessboard(7, 9, 15.0);
  // The clouds an integrator's program meets: every point the same, one row, nothing valid.
  const std::vector<std::pair<std::string, pcl::PointCloud<pcl::PointXYZ>::Ptr>> clouds{
      {"identical points", grid(40, 30, pcl::PointXYZ(1.0f, 2.0f, 500.0f))},
      {"one row", grid(200, 1, pcl::PointXYZ(1.0f, 2.0f, 500.0f))},
      {"no valid point", grid(40, 30, pcl::PointXYZ(nan, nan, nan))}};

  // The capture works and PCL does print here: a bare RANSAC plane on the identical points.
  pcl::console::setVerbosityLevel(pcl::console::L_VERBOSE);
  const std::string control = consoleOutputOf([&] {
    const auto model = pcl::make_shared<pcl::SampleConsensusModelPlane<pcl::PointXYZ>>(clouds[0].second);
    pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, 1.0);
    ransac.setMaxIterations(50);
    ransac.computeModel();
  });
  CHECK_THAT(control, Catch::Matchers::Contains("SampleConsensusModelPlane"));

  for (const auto& [what, cloud] : clouds) {
    INFO(what);
    const cv::Mat image(static_cast<int>(cloud->height), static_cast<int>(cloud->width), CV_8UC1, cv::Scalar(128));
    // Results checked after the capture: Catch's own report must not land in it.
    bool segmented = true, extracted = true, fitted = true, interpolated = true;
    const std::string printed = consoleOutputOf([&, &cloud = cloud] {
      filters::PlaneSegmentation<pcl::PointXYZ> seg;
      seg.setInputCloud(cloud);
      segmented = seg.segment().ok;

      filters::MarkerExtraction<pcl::PointXYZ> ext;
      ext.setInputCloud(cloud);
      ext.setInputImage(image);
      ext.setBoard(board);
      pcl::PointCloud<filters::PointMarker> found;
      extracted = ext.extract(found).ok;

      filters::BoardPlaneEstimation<pcl::PointXYZ> est;
      est.setInputCloud(cloud);
      est.setInputMarkers(someMarkers(board));
      est.setBoard(board);
      fitted = est.estimate().ok;

      filters::MarkerInterpolation<pcl::PointXYZ> interp;
      interp.setInputCloud(cloud);
      interp.setInputMarkers(someMarkers(board));
      filters::BoardPlane flat;
      flat.normal = Eigen::Vector3d(0, 0, -1);  // facing the sensor, 500 mm away
      flat.offset_mm = 500.0;
      interp.setBoardPlane(flat);
      pcl::PointCloud<filters::PointMarker> measured;
      interpolated = interp.compute(measured).ok;
    });
    INFO("printed: " << printed);
    CHECK(printed.empty());
    CHECK_FALSE(segmented);
    CHECK_FALSE(extracted);
    CHECK_FALSE(fitted);
    CHECK_FALSE(interpolated);
    // The caller's own setting, as it was.
    CHECK(pcl::console::getVerbosityLevel() == pcl::console::L_VERBOSE);
  }
  pcl::console::setVerbosityLevel(pcl::console::L_INFO);
}
