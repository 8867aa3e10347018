// PlaneSegmentation: used as a PCL user would, on synthetic scenes with known planes, on real
// structured-light captures, and on inputs it must refuse.
#include "stage_setup.h"
#include "test_support.h"

#include <gantrycal/filters/plane_segmentation.h>

#include <pcl/point_types.h>

#include <chrono>
#include <cmath>
#include <iostream>

using gantrycal::filters::PlaneSegmentation;
using gantrycal::test::printFigures;
using gantrycal::test::renderScene;
using gantrycal::test::rotationXYZdeg;
using gantrycal::test::SyntheticScene;

namespace {
double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

// Fraction of the segmentation's inliers that lie on the board.
double onBoardFraction(const gantrycal::filters::PlaneSegmentationResult& r, const gantrycal::test::SyntheticCapture& c) {
  std::size_t on = 0;
  for (const auto i : r.inliers.indices) on += c.on_board[static_cast<std::size_t>(i)];
  return r.inliers.indices.empty() ? 0.0 : static_cast<double>(on) / static_cast<double>(r.inliers.indices.size());
}

// A board raised above a table, tilted, with clutter, depth noise, holes and flying pixels.
SyntheticScene raisedBoardScene() {
  SyntheticScene s;
  s.R = rotationXYZdeg(12.0, -8.0, 3.0);
  s.depth_sigma_mm = 0.25;
  s.flying_pixels = true;
  s.holes = {{500, 400, 30}, {700, 300, 12}, {100, 900, 60}};
  return s;
}
}  // namespace

TEST_CASE("PlaneSegmentation finds a board raised above a table, with clutter, holes and flying pixels",
          "[filters][segmentation]") {
  const SyntheticScene s = raisedBoardScene();
  const auto capture = renderScene(s);

  PlaneSegmentation<pcl::PointXYZ>::Ptr seg(new PlaneSegmentation<pcl::PointXYZ>);
  seg->setInputCloud(capture.cloud);
  seg->setDistanceThresholdMm(1.0);
  seg->setMinBoardSizeMm(100.0);
  const auto t0 = std::chrono::steady_clock::now();
  const auto result = seg->segment();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  REQUIRE(result.ok);
  CHECK(result.message.empty());
  CHECK(seg->getClassName() == "PlaneSegmentation");
  CHECK(angleDeg(result.plane.normal, capture.true_plane.normal) < 0.01);
  CHECK(std::abs(result.plane.offset_mm - capture.true_plane.offset_mm) < 0.02);
  CHECK(result.rms_mm == Approx(0.25).margin(0.02));
  CHECK(onBoardFraction(result, capture) > 0.999);
  CHECK(result.inliers.indices.size() > 200000);
  // The region covers the marker grid.
  REQUIRE(result.region_mask.rows == s.height);
  REQUIRE(result.region_mask.cols == s.width);
  for (const auto& uv : capture.true_uv)
    CHECK(result.region_mask.at<std::uint8_t>(static_cast<int>(uv.y()), static_cast<int>(uv.x())) == 255);
  CHECK(result.region_polygon.size() >= 4);
  if (printFigures())
    std::cout << "FIGURE segmentation raised sigma 0.25: normal error "
              << angleDeg(result.plane.normal, capture.true_plane.normal) << " deg, offset error "
              << result.plane.offset_mm - capture.true_plane.offset_mm << " mm, rms " << result.rms_mm << ", " << seconds
              << " s\n";
}

TEST_CASE("PlaneSegmentation fits a sheet lying on the table (one plane)", "[filters][segmentation]") {
  SyntheticScene s;
  s.R = rotationXYZdeg(-10.0, 6.0, 0.0);
  s.sheet_on_table = true;
  s.depth_sigma_mm = 0.05;
  const auto capture = renderScene(s);
  PlaneSegmentation<pcl::PointXYZ> seg;
  seg.setInputCloud(capture.cloud);
  const auto result = seg.segment();
  REQUIRE(result.ok);
  CHECK(angleDeg(result.plane.normal, capture.true_plane.normal) < 0.01);
  CHECK(result.rms_mm == Approx(0.05).margin(0.01));
  CHECK(result.plane.offset_mm > 0);  // the normal faces the sensor
}

TEST_CASE("PlaneSegmentation works on every common point type and honours setIndices", "[filters][segmentation]") {
  SyntheticScene s;
  s.depth_sigma_mm = 0.05;
  const auto capture = renderScene(s);
  pcl::PointCloud<pcl::PointXYZRGB>::Ptr rgb(new pcl::PointCloud<pcl::PointXYZRGB>);
  pcl::copyPointCloud(*capture.cloud, *rgb);
  PlaneSegmentation<pcl::PointXYZRGB> seg;
  seg.setInputCloud(rgb);
  // Only the left half of the image: every inlier must come from there.
  seg.setIndices(0, 0, static_cast<std::size_t>(s.height), static_cast<std::size_t>(s.width / 2));
  const auto result = seg.segment();
  REQUIRE(result.ok);
  for (const auto i : result.inliers.indices) REQUIRE(i % s.width < s.width / 2);
  CHECK(angleDeg(result.plane.normal, capture.true_plane.normal) < 0.01);

  pcl::PointCloud<pcl::PointXYZI>::Ptr xyzi(new pcl::PointCloud<pcl::PointXYZI>);
  pcl::copyPointCloud(*capture.cloud, *xyzi);
  PlaneSegmentation<pcl::PointXYZI> seg_i;
  seg_i.setInputCloud(xyzi);
  CHECK(seg_i.segment().ok);
  pcl::PointCloud<pcl::PointXYZRGBA>::Ptr xyzrgba(new pcl::PointCloud<pcl::PointXYZRGBA>);
  pcl::copyPointCloud(*capture.cloud, *xyzrgba);
  PlaneSegmentation<pcl::PointXYZRGBA> seg_a;
  seg_a.setInputCloud(xyzrgba);
  CHECK(seg_a.segment().ok);
}

TEST_CASE("PlaneSegmentation refuses what it cannot use, saying why", "[filters][segmentation][failure]") {
  PlaneSegmentation<pcl::PointXYZ> seg;
  SECTION("no input") {
    const auto r = seg.segment();
    CHECK_FALSE(r.ok);
    CHECK_THAT(r.message, Catch::Contains("setInputCloud"));
  }
  SECTION("unorganized cloud") {
    pcl::PointCloud<pcl::PointXYZ>::Ptr flat(new pcl::PointCloud<pcl::PointXYZ>);
    for (int i = 0; i < 5000; ++i) flat->push_back(pcl::PointXYZ(static_cast<float>(i % 100), static_cast<float>(i / 100), 400.0f));
    seg.setInputCloud(flat);
    const auto r = seg.segment();
    CHECK_FALSE(r.ok);
    CHECK_THAT(r.message, Catch::Contains("PlaneSegmentation") && Catch::Contains("not organized"));
  }
  SECTION("all NaN") {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    pcl::PointCloud<pcl::PointXYZ>::Ptr holes(new pcl::PointCloud<pcl::PointXYZ>(320, 240, pcl::PointXYZ(nan, nan, nan)));
    seg.setInputCloud(holes);
    const auto r = seg.segment();
    CHECK_FALSE(r.ok);
    CHECK_THAT(r.message, Catch::Contains("0 valid points"));
  }
  SECTION("no plane: random depths") {
    pcl::PointCloud<pcl::PointXYZ>::Ptr noise(new pcl::PointCloud<pcl::PointXYZ>(320, 240));
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> z(300.0f, 900.0f);
    for (int v = 0; v < 240; ++v)
      for (int u = 0; u < 320; ++u) {
        const float d = z(rng);
        noise->at(u, v) = pcl::PointXYZ(static_cast<float>(u) * 2.0f, static_cast<float>(v) * 2.0f, d);
      }
    seg.setInputCloud(noise);
    seg.setMaxDepthJumpMm(0);  // keep every point: the plane search itself must fail
    const auto r = seg.segment();
    CHECK_FALSE(r.ok);
    CHECK_THAT(r.message, Catch::Contains("no planar region"));
  }
  SECTION("board smaller than required") {
    SyntheticScene s;
    const auto capture = renderScene(s);
    seg.setInputCloud(capture.cloud);
    seg.setMinBoardSizeMm(2000.0);
    const auto r = seg.segment();
    CHECK_FALSE(r.ok);
    CHECK_THAT(r.message, Catch::Contains("2000 mm across"));
  }
}

TEST_CASE("PlaneSegmentation on real structured-light captures (Open3DV, 58-64 % holes)", "[filters][segmentation][real]") {
  GANTRYCAL_REQUIRE_REAL_DATA("open3dv_eye_to_hand/pos0.pcd");
  for (const char* name : {"pos0", "pos1", "pos2"}) {
    CAPTURE(name);
    const auto r = gantrycal::test::segmentBoard(gantrycal::test::open3dv::cloud(name),
                                                 gantrycal::test::open3dv::kMinBoardSizeMm);
    REQUIRE(r.ok);
    // README: board plane RMS 0.20-0.26 mm when measured.
    CHECK(r.rms_mm > 0.1);
    CHECK(r.rms_mm < 0.35);
    CHECK(r.inliers.indices.size() > 50000);
    if (printFigures()) std::cout << "FIGURE real " << name << " plane rms " << r.rms_mm << " mm, inliers "
                                  << r.inliers.indices.size() << "\n";
  }
}

TEST_CASE("PlaneSegmentation chooses its coarse search grid from the cloud's size", "[filters][segmentation]") {
  PlaneSegmentation<pcl::PointXYZ> seg;
  CHECK(seg.getSearchStridePx() == 0);  // automatic
  const auto stride_of = [&](int w, int h) {
    seg.setInputCloud(pcl::PointCloud<pcl::PointXYZ>::Ptr(new pcl::PointCloud<pcl::PointXYZ>(w, h)));
    return seg.searchStride();
  };
  CHECK(stride_of(640, 480) == 1);
  CHECK(stride_of(1024, 1000) == 1);  // just under 1 MP (2^20 points)
  CHECK(stride_of(1280, 1024) == 4);
  CHECK(stride_of(2048, 2048) == 4);
  CHECK(stride_of(2448, 2048) == 4);
  seg.setSearchStridePx(3);
  CHECK(stride_of(640, 480) == 3);
  seg.setRegionCellPx(2);  // never coarser than the region's cells
  CHECK(stride_of(640, 480) == 2);
}

TEST_CASE("PlaneSegmentation's coarse-to-fine search finds what the full-grid search finds",
          "[filters][segmentation]") {
  // The first test's scene: the coarse search (every 2nd or 4th row and column) must end with
  // the full grid's board.
  const SyntheticScene s = raisedBoardScene();
  const auto capture = renderScene(s);
  const auto run = [&](int stride) {
    PlaneSegmentation<pcl::PointXYZ> seg;
    seg.setInputCloud(capture.cloud);
    seg.setMinBoardSizeMm(100.0);
    seg.setSearchStridePx(stride);
    return seg.segment();
  };
  const auto full = run(1);
  REQUIRE(full.ok);
  CHECK(full.search_stride == 1);
  std::vector<std::uint8_t> in_full(capture.on_board.size(), 0);
  for (const auto i : full.inliers.indices) in_full[static_cast<std::size_t>(i)] = 1;
  for (const int stride : {2, 4}) {
    CAPTURE(stride);
    const auto coarse = run(stride);
    REQUIRE(coarse.ok);
    CHECK(coarse.search_stride == stride);
    // The search saw about 1 / stride^2 of the points; the board was refit on the full grid.
    CHECK(static_cast<double>(coarse.candidate_points) <
          1.1 * static_cast<double>(full.candidate_points) / (stride * stride));
    CHECK(coarse.board_candidate_points < full.candidate_points);
    CHECK(angleDeg(coarse.plane.normal, full.plane.normal) < 1e-3);
    CHECK(std::abs(coarse.plane.offset_mm - full.plane.offset_mm) < 0.005);
    CHECK(coarse.rms_mm == Approx(full.rms_mm).epsilon(0.01));
    std::size_t shared = 0;
    for (const auto i : coarse.inliers.indices) shared += in_full[static_cast<std::size_t>(i)];
    const double n_full = static_cast<double>(full.inliers.indices.size());
    CHECK(static_cast<double>(shared) > 0.999 * n_full);                             // nothing of the board lost
    CHECK(static_cast<double>(coarse.inliers.indices.size()) < 1.001 * n_full);      // nothing added
    CHECK(onBoardFraction(coarse, capture) > 0.999);
    for (const auto& uv : capture.true_uv)
      CHECK(coarse.region_mask.at<std::uint8_t>(static_cast<int>(uv.y()), static_cast<int>(uv.x())) == 255);
  }
}

TEST_CASE("PlaneSegmentation's coarse search honours setIndices and says what it counted", "[filters][segmentation]") {
  SyntheticScene s;
  s.depth_sigma_mm = 0.05;
  const auto capture = renderScene(s);
  PlaneSegmentation<pcl::PointXYZ> seg;
  seg.setInputCloud(capture.cloud);
  seg.setSearchStridePx(4);
  seg.setIndices(0, 0, static_cast<std::size_t>(s.height), static_cast<std::size_t>(s.width / 2));
  const auto result = seg.segment();
  REQUIRE(result.ok);
  CHECK(result.search_stride == 4);
  for (const auto i : result.inliers.indices) REQUIRE(i % s.width < s.width / 2);
  CHECK(angleDeg(result.plane.normal, capture.true_plane.normal) < 0.01);

  // All NaN on a grid searched coarsely: the count is named as an estimate.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  PlaneSegmentation<pcl::PointXYZ> empty;
  empty.setInputCloud(pcl::PointCloud<pcl::PointXYZ>::Ptr(
      new pcl::PointCloud<pcl::PointXYZ>(1280, 1024, pcl::PointXYZ(nan, nan, nan))));
  const auto r = empty.segment();
  CHECK_FALSE(r.ok);
  CHECK(r.search_stride == 4);
  CHECK_THAT(r.message, Catch::Contains("only 0 valid points in the cloud") &&
                            Catch::Contains("one point in every 4 x 4 pixels"));
}

TEST_CASE("PlaneSegmentation's coarse search on real structured-light captures (Open3DV, 58-64 % holes)",
          "[filters][segmentation][real]") {
  // These captures (1022 x 768) are searched on the full grid by default; forced onto the coarse
  // grid of a larger sensor (every 4th row and column) the board must come out the same.
  GANTRYCAL_REQUIRE_REAL_DATA("open3dv_eye_to_hand/pos0.pcd");
  for (const char* name : {"pos0", "pos1", "pos2"}) {
    CAPTURE(name);
    const auto cloud = gantrycal::test::open3dv::cloud(name);
    const auto run = [&](int stride) {
      PlaneSegmentation<pcl::PointXYZ> seg;
      seg.setInputCloud(cloud);
      seg.setMinBoardSizeMm(gantrycal::test::open3dv::kMinBoardSizeMm);
      seg.setSearchStridePx(stride);
      return seg.segment();
    };
    const auto full = run(0);  // automatic: the full grid at this size
    REQUIRE(full.ok);
    CHECK(full.search_stride == 1);
    const auto coarse = run(4);
    REQUIRE(coarse.ok);
    CHECK(coarse.search_stride == 4);
    CHECK(angleDeg(coarse.plane.normal, full.plane.normal) < 0.005);
    CHECK(std::abs(coarse.plane.offset_mm - full.plane.offset_mm) < 0.05);
    std::vector<std::uint8_t> in_full(cloud->size(), 0);
    for (const auto i : full.inliers.indices) in_full[static_cast<std::size_t>(i)] = 1;
    std::size_t shared = 0;
    for (const auto i : coarse.inliers.indices) shared += in_full[static_cast<std::size_t>(i)];
    const double n_full = static_cast<double>(full.inliers.indices.size());
    CHECK(static_cast<double>(shared) > 0.995 * n_full);
    CHECK(static_cast<double>(coarse.inliers.indices.size()) < 1.005 * n_full);
    if (printFigures())
      std::cout << "FIGURE real " << name << " coarse (stride 4) vs full: normal "
                << angleDeg(coarse.plane.normal, full.plane.normal) << " deg, offset "
                << coarse.plane.offset_mm - full.plane.offset_mm << " mm, inliers " << coarse.inliers.indices.size()
                << " / " << full.inliers.indices.size() << "\n";
  }
}
