// The frame of an organized cloud, checked against its grid (cloud_frame.h).
#include <gantrycal/filters/cloud_frame.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace gantrycal::filters {

std::string_view toString(CloudFrame frame) {
  switch (frame) {
    case CloudFrame::camera: return "camera";
    case CloudFrame::opengl: return "opengl";
  }
  return "?";
}

std::optional<CloudFrame> parseCloudFrame(std::string_view text) {
  for (const CloudFrame f : {CloudFrame::camera, CloudFrame::opengl}) {
    if (text == toString(f)) return f;
  }
  return std::nullopt;
}

void toCameraFrame(pcl::PointCloud<pcl::PointXYZ>& cloud, CloudFrame from) {
  if (from == CloudFrame::camera) return;
  for (auto& p : cloud.points) {  // opengl: x right, y up, z backwards
    p.y = -p.y;
    p.z = -p.z;
  }
}

std::vector<calib::GridPoint> gridSample(const pcl::PointCloud<pcl::PointXYZ>& cloud, std::size_t max_points) {
  std::vector<calib::GridPoint> out;
  const std::size_t w = cloud.width, h = cloud.height;
  if (w == 0 || h == 0 || cloud.points.size() != w * h || max_points == 0) return out;
  std::size_t valid = 0;
  for (const auto& p : cloud.points) valid += std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  // Every k-th valid point in grid order: spread over the whole grid, whatever its holes.
  const std::size_t stride = std::max<std::size_t>(1, valid / max_points);
  out.reserve(std::min(valid, max_points) + 1);
  std::size_t k = 0;
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const auto& p = cloud.points[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    if (k++ % stride != 0) continue;
    calib::GridPoint g;
    g.u = static_cast<double>(i % w);
    g.v = static_cast<double>(i / w);
    g.p = Eigen::Vector3d(p.x, p.y, p.z);
    out.push_back(g);
  }
  return out;
}

namespace {

/// `v` with `decimals` decimals.
std::string num(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

constexpr const char* kCameraFrame =
    "gantrycal needs the sensor's camera frame: x along the image's columns, y along its rows, z forward";

/// What a left-handed grid shows, and its two possible causes with their fixes: the points'
/// axis mirrored, or the grid and image mirrored (the data cannot tell which).
std::string mirroredText(const calib::SensorFrameResult& f) {
  if (f.axes_swapped) {
    return "x and y are exchanged (x runs along the image's rows, y along its columns): either the export "
           "exchanged the points' axes (exchange x and y back, or export in the sensor's camera frame) or the grid "
           "and image are transposed (write them back in the sensor's own order)";
  }
  const Eigen::Vector3i& s = f.axis_signs;
  if (s.z() < 0) {
    return "its points lie at z < 0 (median z " + num(f.z_median_mm, 0) +
           " mm) while x runs along the image's columns and y along its rows: z is mirrored (negate z in every "
           "point, or export in the sensor's camera frame)";
  }
  const bool x = s.x() < 0;
  return std::string(x ? "x decreases along the image's columns while y grows along its rows"
                       : "y decreases along the image's rows while x grows along its columns") +
         ". Either the points' " + (x ? "x" : "y") + " is mirrored (a left-handed export: negate " + (x ? "x" : "y") +
         " in every point, or export in the sensor's camera frame) or the image and grid are mirrored (a flip "
         "setting such as " + (x ? "ReverseX" : "ReverseY") + " on in the camera: turn it off and capture again)";
}

constexpr const char* kSkipCheck = " (if this sensor's grid is not a camera's, --set load.verify_frame=false skips this check)";

std::string problemText(const calib::SensorFrameResult& f, const std::string& file) {
  using F = calib::SensorFrameFinding;
  const std::string camera = std::string(kCameraFrame);
  switch (f.finding) {
    case F::mirrored:
      return file + ": the cloud's frame is left-handed against its grid: " + mirroredText(f) + ". " + camera +
             "; a mirrored cloud gives a result no rotation can describe, which checks on the board's plane do not "
             "show";
    case F::opengl:
      return file + ": its points lie at z < 0 (median z " + num(f.z_median_mm, 0) +
             " mm) with y up: the cloud is in OpenGL's camera frame (x right, y up, z backwards); set 'cloud_frame: "
             "opengl' under 'sensor:' in dataset.yaml to have it converted, or export the cloud in the sensor's camera "
             "frame (z forward)";
    case F::behind:
      return file + ": its points lie at z < 0 (median z " + num(f.z_median_mm, 0) +
             " mm): the sensor looks along -z in this frame. " + camera + ": export the cloud in it";
    case F::not_on_rays:
      return file + ": its points do not lie on the rays of the grid's pixels through one centre (" +
             (std::isfinite(f.residual_quantile_px)
                  ? "a tenth of them " + num(f.residual_quantile_px, 1) + " px or more"
                  : std::string("far")) +
             " off the best pinhole model; " + num(100.0 * (1.0 - f.front_fraction), 0) +
             " % of the points at z < 0): the cloud looks transformed into another frame (a robot, world or user frame "
             "set in the sensor's software, or a merged cloud). " +
             camera + ": export it in the sensor's own frame" + kSkipCheck;
    case F::off_centre:
      return file + ": its grid sees the points from a centre far from the image (principal point (" + num(f.cx, 0) +
             ", " + num(f.cy, 0) +
             ") px): the cloud looks moved into another frame (a robot, world or user frame set in the sensor's "
             "software). " +
             camera + ": export it in the sensor's own frame" + kSkipCheck;
    default: return {};
  }
}

}  // namespace

CloudFrameCheck checkCloudFrame(const pcl::PointCloud<pcl::PointXYZ>& cloud, const std::string& file_name,
                                const calib::SensorFrameOptions& options) {
  CloudFrameCheck out;
  out.fit = calib::checkSensorFrame(gridSample(cloud), static_cast<int>(cloud.width), static_cast<int>(cloud.height),
                                    options);
  out.problem = problemText(out.fit, file_name);
  if (out.fit.finding == calib::SensorFrameFinding::turned) {
    const char* turn = out.fit.axes_swapped ? "90 deg" : "180 deg";
    out.warning = file_name + ": x and y do not run along the image's columns and rows: the cloud's frame is the "
                  "camera's turned by " + turn + " about the optical axis; the calibration is of this frame, not of the "
                  "camera's";
  }
  return out;
}

}  // namespace gantrycal::filters
