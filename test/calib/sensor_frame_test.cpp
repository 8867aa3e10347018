// Is an organized cloud in its sensor's camera frame (calib/common/sensor_frame.h, issue 25): a
// synthetic pinhole grid with lens distortion and a scene of several depths, written in the frames
// real exports use, each named for what it is.
#include "gantrycal/calib/common/sensor_frame.h"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

using namespace gantrycal::calib;

namespace {

constexpr int kWidth = 320, kHeight = 240;

/// A camera (fx 300, fy 310, principal point (158, 123), Kinect-like distortion) looking at a
/// tilted plane with a box in front of it: depths 450-900 mm. Each point is handed to `frame`
/// (camera frame in, the cloud's frame out) and sits at the pixel that sees it.
template <typename Frame>
std::vector<GridPoint> scene(Frame frame, double noise_mm = 0.0, double outliers = 0.0) {
  std::mt19937 rng(25);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double fx = 300, fy = 310, cx = 158, cy = 123;
  const double k1 = 0.10, k2 = -0.20, p1 = -0.011, p2 = 0.0036;
  std::vector<GridPoint> out;
  for (double a = -0.5; a <= 0.5; a += 0.02) {
    for (double b = -0.38; b <= 0.38; b += 0.02) {
      const double r2 = a * a + b * b;
      const double radial = 1 + k1 * r2 + k2 * r2 * r2;
      const double xd = a * radial + 2 * p1 * a * b + p2 * (r2 + 2 * a * a);
      const double yd = b * radial + p1 * (r2 + 2 * b * b) + 2 * p2 * a * b;
      GridPoint g;
      g.u = fx * xd + cx;
      g.v = fy * yd + cy;
      const bool box = std::abs(a) < 0.2 && std::abs(b) < 0.15;  // 16 % of the view
      const double z = box ? 450.0 : 800.0 + 200.0 * a - 120.0 * b;
      Eigen::Vector3d p = z * Eigen::Vector3d(a, b, 1.0);
      p += (noise_mm * normal(rng) / p.norm()) * p;  // along the ray, as a sensor measures
      if (uniform(rng) < outliers) p *= 0.5 + uniform(rng);  // a flying pixel: anywhere on the ray
      if (uniform(rng) < outliers) p += Eigen::Vector3d(40 * normal(rng), 40 * normal(rng), 0);  // off its ray
      g.p = frame(p);
      out.push_back(g);
    }
  }
  return out;
}

SensorFrameResult check(const std::vector<GridPoint>& points) { return checkSensorFrame(points, kWidth, kHeight); }

}  // namespace

TEST_CASE("sensor frame: a camera-frame cloud with lens distortion, noise and flying pixels is one", "[sensor_frame]") {
  const auto same = [](const Eigen::Vector3d& p) { return p; };
  for (const double outliers : {0.0, 0.03}) {
    CAPTURE(outliers);
    const SensorFrameResult r = check(scene(same, 0.5, outliers));
    CHECK(r.finding == SensorFrameFinding::camera);
    CHECK(r.axis_signs == Eigen::Vector3i(1, 1, 1));
    CHECK_FALSE(r.axes_swapped);
    CHECK(r.median_residual_px < 0.1);
    CHECK(r.residual_quantile_px < 0.2);
    CHECK(r.fx == Approx(300).epsilon(0.01));
    CHECK(r.fy == Approx(310).epsilon(0.01));
    CHECK(r.cx == Approx(158).margin(1.0));
    CHECK(r.cy == Approx(123).margin(1.0));
    CHECK(r.front_fraction == 1.0);
  }
}

TEST_CASE("sensor frame: a mirrored axis is a left-handed frame, named by the axis", "[sensor_frame]") {
  const SensorFrameResult x = check(scene([](Eigen::Vector3d p) { return Eigen::Vector3d(-p.x(), p.y(), p.z()); }));
  CHECK(x.finding == SensorFrameFinding::mirrored);
  CHECK(x.axis_signs == Eigen::Vector3i(-1, 1, 1));
  const SensorFrameResult y = check(scene([](Eigen::Vector3d p) { return Eigen::Vector3d(p.x(), -p.y(), p.z()); }));
  CHECK(y.finding == SensorFrameFinding::mirrored);
  CHECK(y.axis_signs == Eigen::Vector3i(1, -1, 1));
  const SensorFrameResult z = check(scene([](Eigen::Vector3d p) { return Eigen::Vector3d(p.x(), p.y(), -p.z()); }));
  CHECK(z.finding == SensorFrameFinding::mirrored);
  CHECK(z.axis_signs == Eigen::Vector3i(1, 1, -1));
  const SensorFrameResult swapped = check(scene([](Eigen::Vector3d p) { return Eigen::Vector3d(p.y(), p.x(), p.z()); }));
  CHECK(swapped.finding == SensorFrameFinding::mirrored);
  CHECK(swapped.axes_swapped);
}

TEST_CASE("sensor frame: OpenGL's y up and z backwards, a frame behind the sensor and turned frames", "[sensor_frame]") {
  const SensorFrameResult gl = check(scene([](Eigen::Vector3d p) { return Eigen::Vector3d(p.x(), -p.y(), -p.z()); }));
  CHECK(gl.finding == SensorFrameFinding::opengl);
  CHECK(gl.axis_signs == Eigen::Vector3i(1, -1, -1));
  CHECK(gl.z_median_mm < -400);
  const SensorFrameResult behind =
      check(scene([](Eigen::Vector3d p) { return Eigen::Vector3d(-p.x(), p.y(), -p.z()); }));
  CHECK(behind.finding == SensorFrameFinding::behind);
  const SensorFrameResult half = check(scene([](Eigen::Vector3d p) { return Eigen::Vector3d(-p.x(), -p.y(), p.z()); }));
  CHECK(half.finding == SensorFrameFinding::turned);
  CHECK_FALSE(half.axes_swapped);
  const SensorFrameResult quarter =
      check(scene([](Eigen::Vector3d p) { return Eigen::Vector3d(-p.y(), p.x(), p.z()); }));
  CHECK(quarter.finding == SensorFrameFinding::turned);
  CHECK(quarter.axes_swapped);
}

TEST_CASE("sensor frame: a cloud moved into another frame is not on the grid's rays", "[sensor_frame]") {
  // A small turn and shift (a hand-eye result applied by the sensor's software) ...
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 0.3, 0).normalized()).toRotationMatrix();
  const SensorFrameResult moved = check(scene([&](Eigen::Vector3d p) { return Eigen::Vector3d(r * p + Eigen::Vector3d(100, -50, 200)); }));
  CHECK(moved.finding == SensorFrameFinding::not_on_rays);
  CHECK(moved.residual_quantile_px > 2.0);
  // ... and the base frame of a gantry whose sensor looks down from 500 mm: z from -400 to 100.
  const SensorFrameResult base = check(scene([](Eigen::Vector3d p) {
    return Eigen::Vector3d(300 + p.x(), 400 - p.y(), 500 - p.z());
  }));
  CHECK(base.finding == SensorFrameFinding::not_on_rays);
  // A shift alone, of a scene whose points all lie at one depth, keeps the rays' directions
  // affine in the pixels: only the principal point shows it.
  std::vector<GridPoint> flat = scene([](Eigen::Vector3d p) { return Eigen::Vector3d(p * (700.0 / p.z())); });
  for (GridPoint& g : flat) g.p += Eigen::Vector3d(1000, 0, 0);
  const SensorFrameResult shifted = check(flat);
  CHECK(shifted.finding == SensorFrameFinding::off_centre);
  CHECK(shifted.cx < -160);
}

TEST_CASE("sensor frame: too few points, or all in one corner, decide nothing", "[sensor_frame]") {
  std::vector<GridPoint> all = scene([](Eigen::Vector3d p) { return p; });
  std::vector<GridPoint> few(all.begin(), all.begin() + 150);
  CHECK(check(few).finding == SensorFrameFinding::undecided);
  std::vector<GridPoint> corner;
  for (const GridPoint& g : all) {
    if (g.u < 40 && g.v < 30) corner.push_back(g);
  }
  CHECK(check(corner).finding == SensorFrameFinding::undecided);
  CHECK(check({}).finding == SensorFrameFinding::undecided);
  CHECK(std::string(sensorFrameFindingName(SensorFrameFinding::not_on_rays)) == "not_on_rays");
}
