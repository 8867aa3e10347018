// The cloud's frame checked from its grid (filters/cloud_frame.h, issue 25) on real clouds no one
// here made: PCL's Kinect and stereo clouds, a structured-light sensor's, a Kinect v2's depth maps
// with its lens distortion — each is its sensor's camera frame — and the same clouds written the
// ways real exports get it wrong, each named for what it is.
#include "test_support.h"

#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/filters/cloud_frame.h>

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <pcl/io/pcd_io.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace gantrycal;
using Catch::Matchers::Contains;
using calib::SensorFrameFinding;

namespace {

/// `cloud` with every valid point written as m * p + t (mm).
pcl::PointCloud<pcl::PointXYZ> transformed(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Eigen::Matrix3f& m,
                                           const Eigen::Vector3f& t = Eigen::Vector3f::Zero()) {
  pcl::PointCloud<pcl::PointXYZ> out = cloud;
  for (auto& p : out.points) {
    if (std::isfinite(p.x)) p.getVector3fMap() = m * p.getVector3fMap() + t;
  }
  return out;
}

Eigen::Matrix3f diag(float x, float y, float z) { return Eigen::Vector3f(x, y, z).asDiagonal(); }

/// The real clouds: each as loaded, in mm.
std::vector<std::pair<std::string, filters::Capture>> realClouds() {
  std::vector<std::pair<std::string, filters::Capture>> out;
  const fs::path real = test::realDataDir();
  for (const char* f : {"pcl_test/office1.pcd", "pcl_test/five_people.pcd", "pcl_test/table_scene_mug_stereo_textured.pcd",
                        "pcl_test/milk_cartoon_all_small_clorox.pcd", "pcl_test/grabber_frame_20121214T142255.814212.pcd",
                        "open3dv_eye_to_hand/pos0.pcd", "open3dv_eye_to_hand/pos1.pcd", "open3dv_eye_to_hand/pos2.pcd"}) {
    filters::CaptureLoadOptions o;
    if (std::string(f).find("open3dv") != std::string::npos) o.image_file = real / fs::path(f).replace_extension(".bmp");
    out.emplace_back(f, filters::loadCapture(real / f, o));
  }
  // A Kinect v2's depth maps, back-projected with its lens distortion (kinect2_ir/README).
  for (const char* frame : {"0000", "0030", "0060", "0099"}) {
    filters::CaptureLoadOptions o;
    filters::DepthIntrinsics k;
    k.fx = 378.4166;
    k.fy = 383.1919;
    k.cx = 253.6689;
    k.cy = 190.0547;
    k.distortion = {0.102083, -0.203103, -0.0112517, 0.00363722, -0.111378};
    o.depth = filters::DepthMapOptions{k, 1.0, filters::DepthKind::z};
    o.image_file = real / "kinect2_ir" / (std::string(frame) + "_ir.png");
    const fs::path depth = real / "kinect2_ir" / (std::string(frame) + "_depth.png");
    if (fs::exists(depth)) out.emplace_back(depth.filename().string(), filters::loadCapture(depth, o));
  }
  return out;
}

}  // namespace

TEST_CASE("cloud frame: every real cloud is in its sensor's camera frame", "[cloud_frame][real]") {
  GANTRYCAL_REQUIRE_REAL_DATA("pcl_test/office1.pcd");
  GANTRYCAL_REQUIRE_REAL_DATA("open3dv_eye_to_hand/pos0.pcd");
  GANTRYCAL_REQUIRE_REAL_DATA("kinect2_ir/0000_depth.png");
  const auto clouds = realClouds();
  REQUIRE(clouds.size() == 12);
  for (const auto& [name, capture] : clouds) {
    INFO(name);
    // The loader checked the PCD files; the depth maps it made itself: checked here.
    const filters::CloudFrameCheck check = filters::checkCloudFrame(*capture.cloud, name);
    CHECK(check.fit.finding == SensorFrameFinding::camera);
    CHECK(check.problem.empty());
    CHECK(check.warning.empty());
    CHECK(check.fit.median_residual_px < 0.5);
    CHECK(check.fit.residual_quantile_px < 1.0);
    std::printf("cloud frame of %s: %s, residual median %.3f px, 90 %% %.3f px\n", name.c_str(),
                calib::sensorFrameFindingName(check.fit.finding), check.fit.median_residual_px,
                check.fit.residual_quantile_px);
    CHECK(check.fit.points > 1000);
    if (capture.format != filters::CaptureFormat::depth) {
      CHECK(capture.frame.finding == SensorFrameFinding::camera);
      CHECK(capture.frame_problem.empty());
    }
  }
}

TEST_CASE("cloud frame: real clouds mirrored, in OpenGL's frame, turned or moved into a robot frame are named",
          "[cloud_frame][real]") {
  GANTRYCAL_REQUIRE_REAL_DATA("pcl_test/office1.pcd");
  GANTRYCAL_REQUIRE_REAL_DATA("open3dv_eye_to_hand/pos0.pcd");
  GANTRYCAL_REQUIRE_REAL_DATA("kinect2_ir/0000_depth.png");
  // A robot's base frame seen by a sensor looking down from 1.2 m, and a small hand-eye turn.
  const Eigen::Matrix3f down = diag(1, -1, -1);
  const Eigen::Matrix3f tilt =
      Eigen::AngleAxisf(0.35f, Eigen::Vector3f(1.0f, 0.4f, 0.2f).normalized()).toRotationMatrix();
  for (const auto& [name, capture] : realClouds()) {
    INFO(name);
    const auto& cloud = *capture.cloud;
    const filters::CloudFrameCheck x = filters::checkCloudFrame(transformed(cloud, diag(-1, 1, 1)), name);
    CHECK(x.fit.finding == SensorFrameFinding::mirrored);
    CHECK_THAT(x.problem, Contains(name) && Contains("left-handed") && Contains("negate x in every point") &&
                                  Contains("ReverseX"));
    const filters::CloudFrameCheck y = filters::checkCloudFrame(transformed(cloud, diag(1, -1, 1)), name);
    CHECK(y.fit.finding == SensorFrameFinding::mirrored);
    CHECK_THAT(y.problem, Contains("negate y in every point") && Contains("ReverseY"));
    const filters::CloudFrameCheck gl = filters::checkCloudFrame(transformed(cloud, diag(1, -1, -1)), name);
    CHECK(gl.fit.finding == SensorFrameFinding::opengl);
    CHECK_THAT(gl.problem, Contains("OpenGL") && Contains("cloud_frame: opengl"));
    const filters::CloudFrameCheck turned = filters::checkCloudFrame(transformed(cloud, diag(-1, -1, 1)), name);
    CHECK(turned.fit.finding == SensorFrameFinding::turned);
    CHECK(turned.problem.empty());
    CHECK_THAT(turned.warning, Contains("turned by 180 deg"));
    const filters::CloudFrameCheck base =
        filters::checkCloudFrame(transformed(cloud, down * tilt, Eigen::Vector3f(300, 400, 1200)), name);
    CHECK(base.fit.finding == SensorFrameFinding::not_on_rays);
    CHECK_THAT(base.problem, Contains("transformed into another frame") && Contains("load.verify_frame=false"));
  }
}

TEST_CASE("cloud frame: a cloud declared in OpenGL's frame is converted when loaded, and the check can be skipped",
          "[cloud_frame][real]") {
  GANTRYCAL_REQUIRE_REAL_DATA("open3dv_eye_to_hand/pos0.pcd");
  const fs::path real = test::realDataDir() / "open3dv_eye_to_hand";
  filters::CaptureLoadOptions camera;
  camera.image_file = real / "pos0.bmp";
  const filters::Capture original = filters::loadCapture(real / "pos0.pcd", camera);

  const fs::path dir = test::scratchDir("cloud_frame_opengl");
  const fs::path gl_file = dir / "pos0_opengl.pcd";
  pcl::PointCloud<pcl::PointXYZ> gl = transformed(*original.cloud, diag(1, -1, -1));
  REQUIRE(pcl::io::savePCDFileBinary(gl_file.string(), gl) == 0);

  const filters::Capture refused = filters::loadCapture(gl_file, camera);
  CHECK(refused.frame.finding == SensorFrameFinding::opengl);
  CHECK_THAT(refused.frame_problem, Contains("pos0_opengl.pcd") && Contains("cloud_frame: opengl"));
  CHECK(refused.depth_min_mm < 0);

  filters::CaptureLoadOptions declared = camera;
  declared.frame = filters::CloudFrame::opengl;
  const filters::Capture converted = filters::loadCapture(gl_file, declared);
  CHECK(converted.frame.finding == SensorFrameFinding::camera);
  CHECK(converted.frame_problem.empty());
  CHECK(converted.depth_min_mm == Approx(original.depth_min_mm));
  CHECK(converted.depth_max_mm == Approx(original.depth_max_mm));
  for (std::size_t i = 0; i < original.cloud->size(); i += 997) {
    const auto& a = original.cloud->points[i];
    const auto& b = converted.cloud->points[i];
    if (!std::isfinite(a.x)) continue;
    CHECK(b.x == a.x);
    CHECK(b.y == a.y);
    CHECK(b.z == a.z);
  }

  filters::CaptureLoadOptions unchecked = camera;
  unchecked.verify_frame = false;
  const filters::Capture skipped = filters::loadCapture(gl_file, unchecked);
  CHECK(skipped.frame.finding == SensorFrameFinding::undecided);
  CHECK(skipped.frame_problem.empty());

  CHECK(filters::parseCloudFrame("opengl") == filters::CloudFrame::opengl);
  CHECK(filters::parseCloudFrame("camera") == filters::CloudFrame::camera);
  CHECK_FALSE(filters::parseCloudFrame("OpenGL").has_value());
}
