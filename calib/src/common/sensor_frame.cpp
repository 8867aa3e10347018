// Is an organized cloud in its sensor's camera frame (sensor_frame.h).
#include "gantrycal/calib/common/sensor_frame.h"

#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>

namespace gantrycal::calib {

const char* sensorFrameFindingName(SensorFrameFinding finding) {
  switch (finding) {
    case SensorFrameFinding::camera: return "camera";
    case SensorFrameFinding::undecided: return "undecided";
    case SensorFrameFinding::turned: return "turned";
    case SensorFrameFinding::mirrored: return "mirrored";
    case SensorFrameFinding::opengl: return "opengl";
    case SensorFrameFinding::behind: return "behind";
    case SensorFrameFinding::not_on_rays: return "not_on_rays";
    case SensorFrameFinding::off_centre: return "off_centre";
  }
  return "?";
}

namespace {

constexpr int kTerms = 10;

/// The terms of the linear model of sensor_frame.h for the normalized point (a, b).
Eigen::Matrix<double, 1, kTerms> terms(double a, double b) {
  const double r2 = a * a + b * b;
  Eigen::Matrix<double, 1, kTerms> t;
  t << 1.0, a, b, a * a, a * b, b * b, a * r2, b * r2, a * r2 * r2, b * r2 * r2;
  return t;
}

/// The value below which a fraction q of `values` lies.
double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  const auto k = std::min(values.size() - 1, static_cast<std::size_t>(q * static_cast<double>(values.size())));
  const auto at = values.begin() + static_cast<std::ptrdiff_t>(k);
  std::nth_element(values.begin(), at, values.end());
  return *at;
}

double median(std::vector<double> values) { return quantile(std::move(values), 0.5); }

/// The image coordinates' model fitted to the rows `use` of (terms, uv): least squares, each
/// column of the terms scaled to unit norm first (a, b and their powers differ by orders).
Eigen::Matrix<double, kTerms, 2> fitModel(const Eigen::MatrixXd& t, const Eigen::MatrixXd& uv,
                                          const std::vector<int>& use) {
  Eigen::MatrixXd a(use.size(), kTerms);
  Eigen::MatrixXd b(use.size(), 2);
  for (std::size_t i = 0; i < use.size(); ++i) {
    a.row(static_cast<Eigen::Index>(i)) = t.row(use[i]);
    b.row(static_cast<Eigen::Index>(i)) = uv.row(use[i]);
  }
  Eigen::Matrix<double, kTerms, 1> scale;
  for (int j = 0; j < kTerms; ++j) {
    const double n = a.col(j).norm();
    scale(j) = n > 0 ? 1.0 / n : 1.0;
  }
  const Eigen::MatrixXd scaled = a * scale.asDiagonal();
  Eigen::Matrix<double, kTerms, 2> c = scaled.colPivHouseholderQr().solve(b);
  return scale.asDiagonal() * c;
}

}  // namespace

SensorFrameResult checkSensorFrame(const std::vector<GridPoint>& points, int width, int height,
                                   const SensorFrameOptions& options) {
  SensorFrameResult r;
  std::vector<double> zs;
  zs.reserve(points.size());
  int front = 0;
  double umin = width, umax = 0, vmin = height, vmax = 0;
  for (const GridPoint& g : points) {
    zs.push_back(g.p.z());
    if (g.p.z() > 0) ++front;
    umin = std::min(umin, g.u);
    umax = std::max(umax, g.u);
    vmin = std::min(vmin, g.v);
    vmax = std::max(vmax, g.v);
  }
  r.points = static_cast<int>(points.size());
  if (points.empty()) return r;
  r.z_median_mm = median(zs);
  r.front_fraction = static_cast<double>(front) / static_cast<double>(points.size());
  const bool spread = umax - umin >= 0.1 * width && vmax - vmin >= 0.1 * height;
  if (r.points < options.min_points || !spread) return r;

  // Points at z = 0 (or on both sides of it) have no finite a, b: left out of the fit; a cloud
  // with many of them is not in a frame centred on the sensor.
  Eigen::MatrixXd t(points.size(), kTerms);
  Eigen::MatrixXd uv(points.size(), 2);
  int n = 0;
  for (const GridPoint& g : points) {
    const double a = g.p.x() / g.p.z(), b = g.p.y() / g.p.z();
    if (!std::isfinite(a) || !std::isfinite(b) || std::abs(a) > 1e3 || std::abs(b) > 1e3) continue;
    t.row(n) = terms(a, b);
    uv.row(n) << g.u, g.v;
    ++n;
  }
  r.points = n;
  if (n < options.min_points) {
    r.finding = SensorFrameFinding::not_on_rays;
    r.median_residual_px = std::numeric_limits<double>::infinity();
    r.residual_quantile_px = r.median_residual_px;
    return r;
  }
  t.conservativeResize(n, Eigen::NoChange);
  uv.conservativeResize(n, Eigen::NoChange);

  // Trimmed least squares: flying pixels and the odd mixed point do not steer the fit.
  std::vector<int> use(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) use[static_cast<std::size_t>(i)] = i;
  Eigen::Matrix<double, kTerms, 2> c;
  std::vector<double> residual(static_cast<std::size_t>(n));
  for (int round = 0; round < 3; ++round) {
    c = fitModel(t, uv, use);
    const Eigen::MatrixXd e = t * c - uv;
    for (int i = 0; i < n; ++i) residual[static_cast<std::size_t>(i)] = e.row(i).norm();
    const double keep_below = std::max(3.0 * median(residual), 0.5);
    std::vector<int> kept;
    for (int i = 0; i < n; ++i) {
      if (residual[static_cast<std::size_t>(i)] <= keep_below) kept.push_back(i);
    }
    if (static_cast<int>(kept.size()) < options.min_points) break;
    use = std::move(kept);
  }
  r.median_residual_px = median(residual);
  r.residual_quantile_px = quantile(residual, options.residual_quantile);
  r.cx = c(0, 0);
  r.cy = c(0, 1);

  // The linear part: u against a and b, v against a and b.
  const double c1 = c(1, 0), c2 = c(2, 0), d1 = c(1, 1), d2 = c(2, 1);
  r.axes_swapped = std::abs(c2) + std::abs(d1) > std::abs(c1) + std::abs(d2);
  r.fx = r.axes_swapped ? std::abs(c2) : std::abs(c1);
  r.fy = r.axes_swapped ? std::abs(d1) : std::abs(d2);
  if (r.residual_quantile_px > options.max_residual_px) {
    r.finding = SensorFrameFinding::not_on_rays;
    return r;
  }
  int sz = 0;
  if (r.front_fraction >= options.side_fraction) sz = 1;
  if (1.0 - r.front_fraction >= options.side_fraction) sz = -1;
  if (sz == 0) {
    r.finding = SensorFrameFinding::not_on_rays;  // a camera sees only what is in front of it
    return r;
  }
  const double k = options.max_principal_point_outside;
  if (r.cx < -k * width || r.cx > (1 + k) * width || r.cy < -k * height || r.cy > (1 + k) * height) {
    r.finding = SensorFrameFinding::off_centre;
    return r;
  }
  // u = c1 a with a = x / z, x = sx X, z = sz Z (X, Y, Z the camera's): u = c1 sx sz X / Z, so
  // fx > 0 gives sx = sign(c1) sz; the same for y. The frame's handedness is sx sy sz, the sign
  // of det(linear part) times sz (a swap of x and y is a reflection too).
  const double det = c1 * d2 - c2 * d1;
  const int handed = (det > 0 ? 1 : -1) * sz;
  const int sx = ((r.axes_swapped ? c2 : c1) > 0 ? 1 : -1) * sz;
  const int sy = ((r.axes_swapped ? d1 : d2) > 0 ? 1 : -1) * sz;
  r.axis_signs = Eigen::Vector3i(sx, sy, sz);
  if (handed < 0) {
    r.finding = SensorFrameFinding::mirrored;
  } else if (sz < 0) {
    r.finding = !r.axes_swapped && sx > 0 && sy < 0 ? SensorFrameFinding::opengl : SensorFrameFinding::behind;
  } else if (r.axes_swapped || sx < 0 || sy < 0) {
    r.finding = SensorFrameFinding::turned;
  } else {
    r.finding = SensorFrameFinding::camera;
  }
  return r;
}

}  // namespace gantrycal::calib
