// MarkerInterpolation: area_ratio (the seed paper) and ray_plane (ours) against the true 3D
// positions of synthetic markers, NaN holes, the registered point type as PCD, real captures,
// and the failures.
#include "stage_setup.h"
#include "test_support.h"

#include <gantrycal/filters/marker_interpolation.h>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <iostream>

using namespace gantrycal::filters;
using namespace gantrycal::test;  // the stage-test helpers: stage_setup.h, synthetic_board.h, test_support.h

namespace {
// Markers at their true image positions (isolates interpolation from extraction).
pcl::PointCloud<PointMarker>::Ptr trueMarkers(const gantrycal::test::SyntheticCapture& c, int cols) {
  pcl::PointCloud<PointMarker>::Ptr m(new pcl::PointCloud<PointMarker>);
  for (std::size_t i = 0; i < c.true_uv.size(); ++i) {
    PointMarker p;
    p.u = static_cast<float>(c.true_uv[i].x());
    p.v = static_cast<float>(c.true_uv[i].y());
    p.id = static_cast<int>(i);
    p.row = p.id / cols;
    p.col = p.id % cols;
    m->push_back(p);
  }
  return m;
}

double rms3d(const pcl::PointCloud<PointMarker>& m, const std::vector<Eigen::Vector3d>& truth) {
  double ss = 0;
  int n = 0;
  for (const auto& p : m) {
    if (!p.valid()) continue;
    ss += (p.getVector3fMap().cast<double>() - truth[static_cast<std::size_t>(p.id)]).squaredNorm();
    ++n;
  }
  return n ? std::sqrt(ss / n) : -1.0;
}

/// Gives `interp` the capture's cloud, its true markers and the board plane segmented from the
/// cloud (required to be found).
void onSegmentedPlane(MarkerInterpolation<pcl::PointXYZ>& interp, const gantrycal::test::SyntheticCapture& capture,
                      int cols) {
  const auto plane = segmentBoard(capture.cloud);
  REQUIRE(plane.ok);
  interp.setInputCloud(capture.cloud);
  interp.setInputMarkers(trueMarkers(capture, cols));
  interp.setBoardPlane(plane.plane);
}
}  // namespace

TEST_CASE("MarkerInterpolation: ray_plane beats area_ratio at sensor depth noise", "[filters][interpolation]") {
  for (const double sigma : {0.05, 0.25}) {
    CAPTURE(sigma);
    SyntheticScene s;
    s.R = rotationXYZdeg(12.0, -9.0, 3.0);
    s.depth_sigma_mm = sigma;
    s.seed = 11;
    const auto capture = renderScene(s);
    MarkerInterpolation<pcl::PointXYZ> interp;
    onSegmentedPlane(interp, capture, s.board.cols);
    pcl::PointCloud<PointMarker> ray, area;
    const auto r_ray = interp.compute(ray);
    interp.setMethod(InterpolationMethod::area_ratio);
    const auto r_area = interp.compute(area);
    REQUIRE(r_ray.ok);
    REQUIRE(r_area.ok);
    CHECK(r_ray.markers_valid == 63);
    CHECK(r_area.markers_valid == 63);
    const double e_ray = rms3d(ray, capture.true_xyz), e_area = rms3d(area, capture.true_xyz);
    CHECK(e_ray <= (sigma < 0.1 ? 0.01 : 0.02));
    CHECK(e_area > 2.0 * e_ray);
    if (printFigures())
      std::cout << "FIGURE interpolation (true uv) sigma " << sigma << ": ray_plane " << e_ray << " mm, area_ratio "
                << e_area << " mm\n";
  }
}

TEST_CASE("MarkerInterpolation: a marker under a NaN hole is lost by area_ratio, kept by ray_plane",
          "[filters][interpolation]") {
  SyntheticScene s;
  s.R = rotationXYZdeg(6.0, 10.0, 0.0);
  s.depth_sigma_mm = 0.05;
  auto truth_uv = renderScene(s).true_uv;  // where the markers fall
  s.holes = {{truth_uv[20].x() + 1.5, truth_uv[20].y() - 2.0, 9.0}, {truth_uv[40].x(), truth_uv[40].y(), 4.0}};
  const auto capture = renderScene(s);
  MarkerInterpolation<pcl::PointXYZ> interp;
  onSegmentedPlane(interp, capture, s.board.cols);
  pcl::PointCloud<PointMarker> ray, area;
  REQUIRE(interp.compute(ray).ok);
  interp.setMethod(InterpolationMethod::area_ratio);
  const auto r_area = interp.compute(area);
  REQUIRE(r_area.ok);
  for (const std::size_t i : {std::size_t{20}, std::size_t{40}}) {
    CAPTURE(i);
    CHECK(area[i].markerStatus() == MarkerStatus::nan_neighbour);
    CHECK(area[i].weight == 0.0f);
    CHECK(std::isnan(area[i].x));
    REQUIRE(ray[i].valid());
    CHECK((ray[i].getVector3fMap().cast<double>() - capture.true_xyz[i]).norm() <= 0.03);
  }
  CHECK(r_area.markers_valid == 61);
  REQUIRE(r_area.unusable.size() == 2);
  CHECK_THAT(r_area.unusable[0], Catch::Contains("marker [2, 2]") && Catch::Contains("nan_neighbour"));
}

TEST_CASE("MarkerInterpolation output is a registered PCL point type: saved and read back as PCD",
          "[filters][interpolation][pcd]") {
  SyntheticScene s;
  const auto capture = renderScene(s);
  MarkerInterpolation<pcl::PointXYZ> interp;
  onSegmentedPlane(interp, capture, s.board.cols);
  pcl::PointCloud<PointMarker> measured;
  REQUIRE(interp.compute(measured).ok);
  const auto file = (gantrycal::test::scratchDir("marker_pcd") / "markers.pcd").string();
  REQUIRE(pcl::io::savePCDFileBinary(file, measured) == 0);
  pcl::PointCloud<PointMarker> back;
  REQUIRE(pcl::io::loadPCDFile<PointMarker>(file, back) == 0);
  REQUIRE(back.size() == measured.size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    CHECK(back[i].x == measured[i].x);
    CHECK(back[i].u == measured[i].u);
    CHECK(back[i].row == measured[i].row);
    CHECK(back[i].col == measured[i].col);
    CHECK(back[i].id == measured[i].id);
    CHECK(back[i].weight == measured[i].weight);
    CHECK(back[i].status == measured[i].status);
  }
}

TEST_CASE("MarkerInterpolation refuses what it cannot use", "[filters][interpolation][failure]") {
  const SyntheticScene s = sceneWithCamera(320, 256, 435.0, 159.5, 127.5);
  const auto capture = renderScene(s);
  MarkerInterpolation<pcl::PointXYZ> interp;
  pcl::PointCloud<PointMarker> out;
  SECTION("no markers") {
    interp.setInputCloud(capture.cloud);
    interp.setMethod(InterpolationMethod::area_ratio);
    CHECK_THAT(interp.compute(out).message, Catch::Contains("setInputMarkers"));
  }
  SECTION("ray_plane without a plane") {
    interp.setInputCloud(capture.cloud);
    interp.setInputMarkers(trueMarkers(capture, s.board.cols));
    const auto r = interp.compute(out);
    CHECK_FALSE(r.ok);
    CHECK_THAT(r.message, Catch::Contains("setBoardPlane"));
  }
  SECTION("unorganized cloud") {
    pcl::PointCloud<pcl::PointXYZ>::Ptr flat(new pcl::PointCloud<pcl::PointXYZ>);
    flat->resize(10);
    interp.setInputCloud(flat);
    interp.setInputMarkers(trueMarkers(capture, s.board.cols));
    interp.setMethod(InterpolationMethod::area_ratio);
    CHECK_THAT(interp.compute(out).message, Catch::Contains("MarkerInterpolation") && Catch::Contains("not organized"));
  }
  SECTION("all NaN: every marker unusable, each one said") {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    pcl::PointCloud<pcl::PointXYZ>::Ptr holes(new pcl::PointCloud<pcl::PointXYZ>(320, 256, pcl::PointXYZ(nan, nan, nan)));
    interp.setInputCloud(holes);
    interp.setInputMarkers(trueMarkers(capture, s.board.cols));
    interp.setBoardPlane(capture.true_plane);
    const auto r = interp.compute(out);
    CHECK_FALSE(r.ok);
    CHECK(r.markers_valid == 0);
    CHECK(r.unusable.size() == 63);
    CHECK_THAT(r.message, Catch::Contains("0 of 63"));
    REQUIRE(out.size() == 63);
    CHECK(out[0].markerStatus() == MarkerStatus::no_valid_rays);
  }
  SECTION("marker outside the grid") {
    auto markers = trueMarkers(capture, s.board.cols);
    (*markers)[0].u = 5000.0f;
    interp.setInputCloud(capture.cloud);
    interp.setInputMarkers(markers);
    interp.setBoardPlane(capture.true_plane);
    const auto r = interp.compute(out);
    CHECK(r.ok);
    CHECK(out[0].markerStatus() == MarkerStatus::outside_cloud);
    CHECK(r.markers_valid == 62);
  }
}

TEST_CASE("The three stages chained on real captures: 77 circles, 40 mm rows, small spread",
          "[filters][interpolation][real]") {
  GANTRYCAL_REQUIRE_REAL_DATA("open3dv_eye_to_hand/pos0.pcd");
  namespace open3dv = gantrycal::test::open3dv;
  for (const char* name : {"pos0", "pos1", "pos2"}) {
    CAPTURE(name);
    const auto cloud = open3dv::cloud(name);
    const auto stages = gantrycal::test::segmentThenExtract(cloud, open3dv::image(name), open3dv::board(), name,
                                                            open3dv::kMinBoardSizeMm);
    const auto& plane = stages.plane;
    const auto& found = stages.found;
    const auto& markers = stages.markers;
    REQUIRE(markers->size() == 77);

    for (const auto method : {InterpolationMethod::ray_plane, InterpolationMethod::area_ratio}) {
      CAPTURE(gantrycal::filters::toString(method));
      MarkerInterpolation<pcl::PointXYZ> interp;
      interp.setInputCloud(cloud);
      interp.setInputMarkers(markers);
      interp.setBoardPlane(plane.plane);
      interp.setMethod(method);
      pcl::PointCloud<PointMarker> measured;
      const auto r = interp.compute(measured);
      REQUIRE(r.ok);
      // Distances between neighbouring circles of a row (nominal 40 mm).
      std::vector<double> d;
      for (int row = 0; row < 11; ++row)
        for (int col = 0; col + 1 < 7; ++col) {
          const auto& a = measured[static_cast<std::size_t>(row * 7 + col)];
          const auto& b = measured[static_cast<std::size_t>(row * 7 + col + 1)];
          if (a.valid() && b.valid()) d.push_back((a.getVector3fMap() - b.getVector3fMap()).norm());
        }
      double mean = 0, var = 0;
      for (const double x : d) mean += x;
      mean /= static_cast<double>(d.size());
      for (const double x : d) var += (x - mean) * (x - mean);
      const double stdev = std::sqrt(var / static_cast<double>(d.size() - 1));
      if (method == InterpolationMethod::ray_plane) {
        CHECK(r.markers_valid == 77);
        CHECK(d.size() == 66);
        CHECK(stdev <= 0.3);
        CHECK(mean == Approx(39.8).margin(0.3));
      }
      if (printFigures())
        std::cout << "FIGURE real " << name << " " << gantrycal::filters::toString(method) << ": valid " << r.markers_valid
                  << ", row neighbours mean " << mean << " mm, std " << stdev << " mm (n " << d.size()
                  << "), plane rms " << plane.rms_mm << " mm, extraction homography rms " << found.homography_rms_px
                  << " px\n";
    }
  }
}
