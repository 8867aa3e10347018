// BoardPlaneEstimation: the board's plane from the cloud around the markers found in the image,
// with a band that follows the measured noise, whatever else the scene holds; and the markers
// MarkerInterpolation leaves out when the cloud around them is off that plane.
#include "stage_setup.h"
#include "synthetic_board.h"
#include "test_support.h"

#include <gantrycal/filters/board_plane_estimation.h>
#include <gantrycal/filters/impl/board_plane_estimation.hpp>
#include <gantrycal/filters/marker_interpolation.h>

#include <cmath>
#include <random>

using namespace gantrycal;
using filters::BoardPlaneEstimation;
using filters::BoardPlaneEstimationResult;
using filters::PointMarker;
using test::renderScene;
using test::SyntheticCapture;
using test::SyntheticScene;

namespace {

/// The markers as MarkerExtraction gives them, from the synthetic truth (the image positions are
/// exact: this isolates the plane stage from the detector).
pcl::PointCloud<PointMarker>::Ptr markersOf(const SyntheticCapture& c, const calib::Board& board) {
  auto markers = pcl::make_shared<pcl::PointCloud<PointMarker>>();
  for (int i = 0; i < board.markerCount(); ++i) {
    PointMarker m;
    m.u = static_cast<float>(c.true_uv[static_cast<std::size_t>(i)].x());
    m.v = static_cast<float>(c.true_uv[static_cast<std::size_t>(i)].y());
    const calib::MarkerRef ref = board.marker(i);
    m.row = ref.row;
    m.col = ref.col;
    m.id = i;
    markers->push_back(m);
  }
  return markers;
}

BoardPlaneEstimationResult estimate(const SyntheticCapture& c, const calib::Board& board,
                                    const std::vector<filters::BoardPlane>& segments = {}) {
  BoardPlaneEstimation<pcl::PointXYZ> est;
  est.setInputCloud(c.cloud);
  est.setInputMarkers(markersOf(c, board));
  est.setBoard(board);
  est.setPlaneSegments(segments);
  return est.estimate();
}

double angleDeg(const filters::BoardPlane& a, const filters::BoardPlane& b) {
  return std::acos(std::min(1.0, std::abs(a.normal.dot(b.normal)))) * 180.0 / M_PI;
}

/// A tilted board at 640 x 512 (fast), with depth noise `sigma_mm`.
SyntheticScene tiltedScene(double sigma_mm) {
  SyntheticScene s = test::sceneWithCamera(640, 512, 870.0, 319.5, 255.5);
  s.R = test::rotationXYZdeg(14.0, -9.0, 3.0);
  s.depth_sigma_mm = sigma_mm;
  return s;
}

/// Replaces every point by f(point) (a depth map read another way).
template <typename F>
void transformPoints(pcl::PointCloud<pcl::PointXYZ>& cloud, F f) {
  for (auto& p : cloud)
    if (std::isfinite(p.z)) p.getVector3fMap() = f(p.getVector3fMap());
}

}  // namespace

TEST_CASE("BoardPlaneEstimation: the band follows the measured noise, the RMS is the board's own",
          "[filters][plane]") {
  for (const double sigma : {0.05, 0.3, 1.0, 3.0}) {
    CAPTURE(sigma);
    const SyntheticScene s = tiltedScene(sigma);
    const auto c = renderScene(s);
    const auto r = estimate(c, s.board);
    REQUIRE(r.ok);
    // The noise measured from the residuals (along z; the board is tilted ~17 deg, so its normal
    // sees ~0.96 of it), the band 3 x that (at least 0.25 mm), the RMS of the inliers ~ the noise:
    // a 1 mm-noise sensor is not cut at a 1 mm band.
    const double normal_sigma = sigma * std::abs(c.true_plane.normal.z());
    CHECK(r.noise_mm == Approx(normal_sigma).epsilon(0.12));
    CHECK(r.threshold_mm == Approx(std::max(0.25, 3.0 * r.noise_mm)).epsilon(0.01));
    CHECK(r.shades == 1);  // no image given: one noise for all
    CHECK(r.rms_mm == Approx(normal_sigma).epsilon(0.12));
    // A point of the plane 0.1 mm per mm of noise off at most, its normal within 0.1 deg per mm.
    CHECK(angleDeg(r.plane, c.true_plane) <= 0.02 + 0.1 * sigma);
    CHECK(std::abs(r.plane.offset_mm - c.true_plane.offset_mm) <= 0.02 + 0.1 * sigma);
    CHECK(r.depth_reading == filters::DepthReading::as_given);
    CHECK(r.noDepthShare() < 0.01);
  }
}

TEST_CASE("BoardPlaneEstimation: the board's area covers the markers and stays on the board",
          "[filters][plane]") {
  const SyntheticScene s = tiltedScene(0.05);
  const auto c = renderScene(s);
  const auto r = estimate(c, s.board);
  REQUIRE(r.ok);
  REQUIRE(r.area_polygon.size() == 4);
  for (const auto& uv : c.true_uv)
    CHECK(cv::pointPolygonTest(r.area_polygon, cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y())),
                               false) > 0);
  // Half a spacing beyond the outer markers: every pixel of the area is the board's (the board's
  // border is 1.5 spacings wide here), none of the table's.
  const auto inside = filters::detail::pixelsInside(r.area_polygon, s.width, s.height);
  REQUIRE(inside.size() == r.area_pixels);
  std::size_t on_board = 0;
  for (const int i : inside) on_board += c.on_board[static_cast<std::size_t>(i)];
  CHECK(on_board == inside.size());
  CHECK(r.off_plane_points <= r.area_points / 100);
}

TEST_CASE("BoardPlaneEstimation: a nearer, larger plane in view does not capture the board's plane",
          "[filters][plane]") {
  // The table pulled in front of the sensor everywhere but on the board (a fixture plate with a
  // window, as a door frame or the gantry's frame is in a real scene): segmentation's "nearest
  // large plane" is that plate; the plane stage, led by the markers, keeps the board's.
  SyntheticScene s = tiltedScene(0.1);
  s.table_z_mm = 300.0;  // nearer than the board (~400 mm)
  const auto c = renderScene(s);
  filters::PlaneSegmentation<pcl::PointXYZ> seg;
  seg.setInputCloud(c.cloud);
  const auto segments = seg.segment();
  REQUIRE(!segments.candidates.empty());
  // The plate comes first among the candidates (nearest, largest), the board second or not at all.
  CHECK(std::abs(segments.candidates.front().plane.offset_mm - 300.0) < 5.0);
  const auto r = estimate(c, s.board, segments.planes());
  REQUIRE(r.ok);
  CHECK(angleDeg(r.plane, c.true_plane) < 0.1);
  CHECK(std::abs(r.plane.offset_mm - c.true_plane.offset_mm) < 0.1);
  // The cross-check names the segment the board lies on, never the plate.
  REQUIRE(r.segment >= 0);
  CHECK(angleDeg(segments.candidates[static_cast<std::size_t>(r.segment)].plane, c.true_plane) < 0.5);
  // Only a wrong plane to cross-check with: no segment named.
  const auto alone = estimate(c, s.board, {segments.candidates.front().plane});
  REQUIRE(alone.ok);
  CHECK(alone.segment == -1);
}

TEST_CASE("BoardPlaneEstimation: with the image, each print shade has its own noise and weight",
          "[filters][plane]") {
  // A time-of-flight sensor's dark squares: 6 x the light squares' noise and a bias away from
  // the sensor growing with the distance (weaker return), which tilts a plane fitted to all alike.
  SyntheticScene s = tiltedScene(0.3);
  s.R = test::rotationXYZdeg(35.0, -9.0, 3.0);
  auto c = renderScene(s);
  std::mt19937 rng(11);
  std::normal_distribution<float> extra(0.0f, 1.8f);
  for (int v = 0; v < s.height; ++v)
    for (int u = 0; u < s.width; ++u) {
      if (c.image.at<std::uint8_t>(v, u) >= 100) continue;
      auto& p = c.cloud->at(u, v);
      if (!std::isfinite(p.z)) continue;
      const float bias = 0.02f * (p.z - 350.0f);  // mm
      p.getVector3fMap() *= (p.z + std::max(0.0f, bias) + extra(rng)) / p.z;
    }
  BoardPlaneEstimation<pcl::PointXYZ> est;
  est.setInputCloud(c.cloud);
  est.setInputMarkers(markersOf(c, s.board));
  est.setBoard(s.board);
  const auto alike = est.estimate();
  est.setInputImage(c.image);
  const auto shaded = est.estimate();
  REQUIRE(alike.ok);
  REQUIRE(shaded.ok);
  CHECK(alike.shades == 1);
  REQUIRE(shaded.shades == 2);
  CHECK(shaded.noise_by_shade_mm[0] > 4.0 * shaded.noise_by_shade_mm[1]);
  CHECK(shaded.noise_by_shade_mm[1] == Approx(0.3 * std::abs(c.true_plane.normal.z())).epsilon(0.15));
  const double err_alike = angleDeg(alike.plane, c.true_plane), err_shaded = angleDeg(shaded.plane, c.true_plane);
  INFO("normal error: " << err_alike << " deg alike, " << err_shaded << " deg by shade");
  CHECK(err_shaded < 0.4 * err_alike);
  CHECK(err_shaded < 0.1);
}

TEST_CASE("BoardPlaneEstimation: holes, a band without depth and points off the board", "[filters][plane]") {
  SyntheticScene s = tiltedScene(0.1);
  SECTION("a band without depth across the middle of the board") {
    auto c = renderScene(s);
    const double v_mid = 0.5 * (c.true_uv.front().y() + c.true_uv.back().y());
    for (int v = static_cast<int>(v_mid) - 25; v <= static_cast<int>(v_mid) + 25; ++v)
      for (int u = 0; u < s.width; ++u) c.cloud->at(u, v).z = std::numeric_limits<float>::quiet_NaN();
    const auto r = estimate(c, s.board);
    REQUIRE(r.ok);
    CHECK(r.noDepthShare() > 0.1);
    CHECK(angleDeg(r.plane, c.true_plane) < 0.1);
  }
  SECTION("40 % of the board's area on another surface 5 mm in front (a clamp, a part on it)") {
    auto c = renderScene(s);
    const double u_cut = c.true_uv.front().x() + 0.4 * (c.true_uv.back().x() - c.true_uv.front().x());
    for (int v = 0; v < s.height; ++v)
      for (int u = 0; u < static_cast<int>(u_cut); ++u) {
        auto& p = c.cloud->at(u, v);
        const float k = (p.z - 5.0f) / p.z;
        p.getVector3fMap() *= k;
      }
    const auto r = estimate(c, s.board);
    REQUIRE(r.ok);
    CHECK(angleDeg(r.plane, c.true_plane) < 0.1);
    CHECK(std::abs(r.plane.offset_mm - c.true_plane.offset_mm) < 0.1);
    CHECK(r.off_plane_points > r.area_points / 4);
  }
}

TEST_CASE("BoardPlaneEstimation: a board found in the image with (almost) no depth says so", "[filters][plane]") {
  SyntheticScene s = tiltedScene(0.1);
  auto c = renderScene(s);
  // Every point but a few of the board's area without depth (a saturated print).
  int kept = 0;
  for (int v = 0; v < s.height; ++v)
    for (int u = 0; u < s.width; ++u) {
      if (!c.on_board[static_cast<std::size_t>(v * s.width + u)]) continue;
      if ((u % 40 == 0 && v % 40 == 0) && kept < 20) {
        ++kept;
        continue;
      }
      c.cloud->at(u, v).z = std::numeric_limits<float>::quiet_NaN();
    }
  const auto r = estimate(c, s.board);
  CHECK_FALSE(r.ok);
  CHECK(r.noDepthShare() > 0.99);
  CHECK_THAT(r.message, Catch::Contains("the board was found in the image (63 markers)") &&
                            Catch::Contains("% of its area has no depth") && Catch::Contains("at least 30 needed"));
}

TEST_CASE("BoardPlaneEstimation: a depth map read the wrong way (range for z, z for range) is named",
          "[filters][plane]") {
  // 1 mm of noise, a board across a quarter of the view at 400 mm: read the wrong way it bends by
  // millimetres; the test must tell that from noise.
  SyntheticScene s = tiltedScene(1.0);
  SECTION("as given") {
    const auto r = estimate(renderScene(s), s.board);
    REQUIRE(r.ok);
    CHECK(r.depth_reading == filters::DepthReading::as_given);
  }
  SECTION("range values read as z: each point too far by |ray|") {
    auto c = renderScene(s);
    transformPoints(*c.cloud, [](const Eigen::Vector3f& p) {
      return Eigen::Vector3f(p * static_cast<float>(filters::detail::rayFactor(p)));
    });
    const auto r = estimate(c, s.board);
    REQUIRE(r.ok);
    CHECK(r.depth_reading == filters::DepthReading::range_read_as_z);
    CHECK(r.noise_range_read_as_z_mm < 0.5 * r.noise_mm);
  }
  SECTION("z values read as range: each point too near by |ray|") {
    auto c = renderScene(s);
    transformPoints(*c.cloud, [](const Eigen::Vector3f& p) {
      return Eigen::Vector3f(p / static_cast<float>(filters::detail::rayFactor(p)));
    });
    const auto r = estimate(c, s.board);
    REQUIRE(r.ok);
    CHECK(r.depth_reading == filters::DepthReading::z_read_as_range);
  }
}

TEST_CASE("BoardPlaneEstimation: bad input is refused with what to do", "[filters][plane][failure]") {
  BoardPlaneEstimation<pcl::PointXYZ> est;
  CHECK_THAT(est.estimate().message, Catch::Contains("setInputCloud"));
  est.setInputCloud(test::emptyCloud(64, 48));
  CHECK_THAT(est.estimate().message, Catch::Contains("setInputMarkers"));
  auto markers = pcl::make_shared<pcl::PointCloud<PointMarker>>();
  PointMarker m;
  m.u = 10;
  m.v = 10;
  m.row = m.col = 0;
  markers->push_back(m);
  est.setInputMarkers(markers);
  est.setBoard(calib::Board::chessboard(7, 9, 15.0));
  const auto r = est.estimate();  // one marker, all NaN: no depth
  CHECK_FALSE(r.ok);
  CHECK_THAT(r.message, Catch::Contains("100 % of its area has no depth"));
}

TEST_CASE("MarkerInterpolation leaves out markers whose surroundings are off the board's plane",
          "[filters][plane][interpolation]") {
  for (const auto method : {filters::InterpolationMethod::ray_plane, filters::InterpolationMethod::area_ratio}) {
    CAPTURE(filters::toString(method));
    SyntheticScene s = tiltedScene(0.1);
    auto c = renderScene(s);
    // Marker [3, 4]: a small object 8 mm in front of the board around it (a screw head, a chip).
    const Eigen::Vector2d at = c.true_uv[static_cast<std::size_t>(3 * s.board.cols + 4)];
    for (int v = static_cast<int>(at.y()) - 12; v <= static_cast<int>(at.y()) + 12; ++v)
      for (int u = static_cast<int>(at.x()) - 12; u <= static_cast<int>(at.x()) + 12; ++u) {
        auto& p = c.cloud->at(u, v);
        p.getVector3fMap() *= (p.z - 8.0f) / p.z;
      }
    const auto plane = estimate(c, s.board);
    REQUIRE(plane.ok);
    filters::MarkerInterpolation<pcl::PointXYZ> interp;
    interp.setInputCloud(c.cloud);
    interp.setInputMarkers(markersOf(c, s.board));
    interp.setMethod(method);
    interp.setBoardPlane(plane.plane);
    interp.setPlaneToleranceMm(plane.threshold_mm);
    pcl::PointCloud<PointMarker> out;
    const auto r = interp.compute(out);
    REQUIRE(r.ok);
    CHECK(r.markers_off_plane == 1);
    CHECK(r.markers_valid == s.board.markerCount() - 1);
    CHECK(out[static_cast<std::size_t>(3 * s.board.cols + 4)].markerStatus() == filters::MarkerStatus::off_plane);
    REQUIRE(r.unusable.size() == 1);
    CHECK_THAT(r.unusable.front(), Catch::Contains("marker [3, 4]") && Catch::Contains("off_plane") &&
                                       Catch::Contains("off the board's plane"));
    // Without the tolerance the marker is measured (on the plane, or on the object for area_ratio).
    interp.setPlaneToleranceMm(0.0);
    CHECK(interp.compute(out).markers_valid == s.board.markerCount());
  }
}
