// The simulator's renderer: ray casting of the table, the board (a box whose top carries the
// print), the clutter and the plate, seen by a pinhole sensor. Per pixel, supersample x supersample rays make
// the anti-aliased intensity; the ray through the pixel centre makes the point of the cloud.
#include "simulator_scene.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace gantrycal::pipeline::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Where the ray o + t d enters the axis-aligned box [lo, hi] (t > 0), and through which axis's
/// face; false when it misses (or starts inside).
inline bool boxEntry(const double o[3], const double d[3], const double lo[3], const double hi[3], double& t_enter,
              int& axis) {
  double t_min = -kInf;
  double t_max = kInf;
  axis = -1;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    const double inv = 1.0 / d[a];
    double t1 = (lo[a] - o[a]) * inv;
    double t2 = (hi[a] - o[a]) * inv;
    if (t1 > t2) std::swap(t1, t2);
    if (t1 > t_min) {
      t_min = t1;
      axis = a;
    }
    t_max = std::min(t_max, t2);
    if (t_min > t_max) return false;
  }
  if (t_min <= 0.0 || axis < 0) return false;
  t_enter = t_min;
  return true;
}

/// The radial undistortion factor r / rd as a table over rd^2, linearly interpolated: a few
/// flops per ray instead of Newton's iterations, within ~1e-10 of backProject() (the table's
/// entries come from it).
class Undistorter {
 public:
  Undistorter(const SensorIntrinsics& in, double rd2_max) : in_(in) {
    constexpr int kEntries = 4096;
    step_ = rd2_max / kEntries;
    table_.resize(kEntries + 2);
    for (std::size_t i = 0; i < table_.size(); ++i) {
      const double rd = std::sqrt(static_cast<double>(i) * step_);
      table_[i] = rd == 0.0 ? 1.0 : backProject(in, in.cx_px + in.fx_px * rd, in.cy_px).x() / rd;
    }
  }
  Eigen::Vector3d ray(double u, double v) const {
    const double xd = (u - in_.cx_px) / in_.fx_px;
    const double yd = (v - in_.cy_px) / in_.fy_px;
    const double t = std::min((xd * xd + yd * yd) / step_, static_cast<double>(table_.size() - 2));
    const auto i = static_cast<std::size_t>(t);
    const double f = t - static_cast<double>(i);
    const double scale = table_[i] + f * (table_[i + 1] - table_[i]);
    return {xd * scale, yd * scale, 1.0};
  }

 private:
  SensorIntrinsics in_;
  double step_ = 1.0;
  std::vector<double> table_;
};

/// Marks the pixels inside each hole blob (a disc with a wavy rim) in the row-major `in_hole`.
void cutHoles(const std::vector<TruthHole>& holes, int width, int height, std::vector<std::uint8_t>& in_hole) {
  for (std::size_t hi = 0; hi < holes.size(); ++hi) {
    const TruthHole& hole = holes[hi];
    const double phase = 1.7 * static_cast<double>(hi) + 0.3;
    const double reach = hole.radius_px * 1.2;
    const int u0 = std::max(0, static_cast<int>(std::floor(hole.center_px.x() - reach)));
    const int u1 = std::min(width - 1, static_cast<int>(std::ceil(hole.center_px.x() + reach)));
    const int v0 = std::max(0, static_cast<int>(std::floor(hole.center_px.y() - reach)));
    const int v1 = std::min(height - 1, static_cast<int>(std::ceil(hole.center_px.y() + reach)));
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        const double dx = u - hole.center_px.x();
        const double dy = v - hole.center_px.y();
        const double rim = hole.radius_px * (1.0 + 0.15 * std::sin(3.0 * std::atan2(dy, dx) + phase));
        if (dx * dx + dy * dy <= rim * rim) in_hole[static_cast<std::size_t>(v) * width + u] = 1;
      }
    }
  }
}

}  // namespace

double PrintedPattern::reflectance(double x, double y) const {
  const int rows = board.rows;
  const int cols = board.cols;
  const double spacing = board.spacing_mm;
  bool is_dark = false;
  switch (board.pattern) {
    case calib::Pattern::chessboard: {
      // (rows + 1) x (cols + 1) squares; the square up-left of inner corner [0, 0] is dark.
      if (x >= -spacing && x < cols * spacing && y >= -spacing && y < rows * spacing) {
        const int j = static_cast<int>(std::floor(x / spacing));
        const int i = static_cast<int>(std::floor(y / spacing));
        is_dark = ((i + j) & 1) == 0;
      }
      break;
    }
    case calib::Pattern::circles: {
      const int j = std::clamp(static_cast<int>(std::lround(x / spacing)), 0, cols - 1);
      const int i = std::clamp(static_cast<int>(std::lround(y / spacing)), 0, rows - 1);
      const double dx = x - j * spacing;
      const double dy = y - i * spacing;
      is_dark = dx * dx + dy * dy < circle_radius * circle_radius;
      break;
    }
    case calib::Pattern::asymmetric_circles: {
      // OpenCV's layout: row i at y = i * spacing / 2, odd rows shifted by spacing / 2.
      const double row_pitch = 0.5 * spacing;
      const int i0 = static_cast<int>(std::floor(y / row_pitch));
      for (int i = i0; i <= i0 + 1 && !is_dark; ++i) {
        if (i < 0 || i >= rows) continue;
        const double shift = (i & 1) ? 0.5 : 0.0;
        const int j = std::clamp(static_cast<int>(std::lround(x / spacing - shift)), 0, cols - 1);
        const double dx = x - (j + shift) * spacing;
        const double dy = y - i * row_pitch;
        is_dark = dx * dx + dy * dy < circle_radius * circle_radius;
      }
      break;
    }
    case calib::Pattern::charuco: {
      const double tx = std::floor(x * texels_per_mm);
      const double ty = std::floor(y * texels_per_mm);
      if (tx >= 0 && ty >= 0 && tx < charuco_texture.cols && ty < charuco_texture.rows) {
        is_dark = charuco_texture.at<std::uint8_t>(static_cast<int>(ty), static_cast<int>(tx)) < 128;
      }
      break;
    }
  }
  return is_dark != (polarity == calib::Polarity::light_on_dark) ? dark : light;
}

Eigen::Vector4d PrintedPattern::printedBounds() const {
  const double rad = circle_radius;
  const int rows = board.rows;
  const int cols = board.cols;
  const double spacing = board.spacing_mm;
  switch (board.pattern) {
    case calib::Pattern::chessboard: return {-spacing, -spacing, cols * spacing, rows * spacing};
    case calib::Pattern::circles: return {-rad, -rad, (cols - 1) * spacing + rad, (rows - 1) * spacing + rad};
    case calib::Pattern::asymmetric_circles:
      return {-rad, -rad, (cols - 1 + (rows > 1 ? 0.5 : 0.0)) * spacing + rad, (rows - 1) * 0.5 * spacing + rad};
    case calib::Pattern::charuco:
      return {0.0, 0.0, charuco_texture.cols / texels_per_mm, charuco_texture.rows / texels_per_mm};
  }
  return Eigen::Vector4d::Zero();
}

Hit Scene::intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
  Hit best;
  const double d_norm = d.norm();
  if (d.z() < 0.0) {
    const double t = (table_z - o.z()) / d.z();
    if (t > 0.0) {
      best.t = t;
      best.surface = Surface::table;
      best.reflectance = table_reflectance;
      best.cos_incidence = -d.z() / d_norm;
    }
  }
  {  // The board: a box in board coordinates, from the table up to its printed top.
    const Eigen::Vector3d rel = o - board_origin;
    const double ob[3] = {rel.dot(ex), rel.dot(ey), o.z()};
    const double db[3] = {d.dot(ex), d.dot(ey), d.z()};
    const double lo[3] = {board_box[0], board_box[1], table_z};
    const double hi[3] = {board_box[2], board_box[3], top_z};
    double t = 0.0;
    int axis = 0;
    if (boxEntry(ob, db, lo, hi, t, axis) && t < best.t) {
      best.t = t;
      if (axis == 2) {
        best.surface = Surface::board_top;
        best.reflectance = print.reflectance(ob[0] + t * db[0], ob[1] + t * db[1]);
      } else {
        best.surface = Surface::board_side;
        best.reflectance = side_reflectance;
      }
      best.cos_incidence = std::abs(db[axis]) / d_norm;
    }
  }
  for (const auto& object : clutter) {
    const double px = o.x() - object.center.x();
    const double py = o.y() - object.center.y();
    const double z1 = table_z + object.height;
    if (object.cylinder) {
      const double radius = object.half.x();
      const double a = d.x() * d.x() + d.y() * d.y();
      const double b = 2.0 * (px * d.x() + py * d.y());
      const double c = px * px + py * py - radius * radius;
      const double disc = b * b - 4.0 * a * c;
      if (a <= 0.0 || disc < 0.0) continue;
      double t_hit = kInf;
      double cos_hit = 1.0;
      const double t_side = (-b - std::sqrt(disc)) / (2.0 * a);
      const double z_side = o.z() + t_side * d.z();
      if (t_side > 0.0 && z_side >= table_z && z_side <= z1) {
        const double nx = (px + t_side * d.x()) / radius;
        const double ny = (py + t_side * d.y()) / radius;
        t_hit = t_side;
        cos_hit = std::abs(nx * d.x() + ny * d.y()) / d_norm;
      } else if (d.z() < 0.0) {
        const double t_top = (z1 - o.z()) / d.z();
        const double qx = px + t_top * d.x();
        const double qy = py + t_top * d.y();
        if (t_top > 0.0 && qx * qx + qy * qy <= radius * radius) {
          t_hit = t_top;
          cos_hit = -d.z() / d_norm;
        }
      }
      if (t_hit < best.t) {
        best.t = t_hit;
        best.surface = Surface::clutter;
        best.reflectance = object.reflectance;
        best.cos_incidence = cos_hit;
      }
    } else {
      const double cr = object.cos_rotation;
      const double sr = object.sin_rotation;
      const double ol[3] = {cr * px + sr * py, -sr * px + cr * py, o.z()};
      const double dl[3] = {cr * d.x() + sr * d.y(), -sr * d.x() + cr * d.y(), d.z()};
      const double lo[3] = {-object.half.x(), -object.half.y(), table_z};
      const double hi[3] = {object.half.x(), object.half.y(), z1};
      double t = 0.0;
      int axis = 0;
      if (boxEntry(ol, dl, lo, hi, t, axis) && t < best.t) {
        best.t = t;
        best.surface = Surface::clutter;
        best.reflectance = object.reflectance * (axis == 2 ? 1.0 : 0.8);
        best.cos_incidence = std::abs(dl[axis]) / d_norm;
      }
    }
  }
  if (plate) {
    const double ob[3] = {o.x(), o.y(), o.z()};
    const double db[3] = {d.x(), d.y(), d.z()};
    double t = 0.0;
    int axis = 0;
    if (boxEntry(ob, db, plate->lo.data(), plate->hi.data(), t, axis) && t < best.t) {
      best.t = t;
      best.surface = Surface::plate;
      best.reflectance = plate->reflectance * (axis == 2 ? 1.0 : 0.8);
      best.cos_incidence = std::abs(db[axis]) / d_norm;
    }
  }
  return best;
}

bool Scene::overlaps(const ClutterObject& object, double clearance) const {
  // Conservative: circles around each footprint, and the board's rectangle grown by the circle.
  const double r_obj = object.half.norm() + clearance;
  const Eigen::Vector3d rel(object.center.x() - board_origin.x(), object.center.y() - board_origin.y(), 0.0);
  const double bx = rel.dot(ex);
  const double by = rel.dot(ey);
  const double qx = std::clamp(bx, board_box[0], board_box[2]);
  const double qy = std::clamp(by, board_box[1], board_box[3]);
  if (std::hypot(bx - qx, by - qy) < r_obj) return true;
  if (plate) {  // nothing stands under the plate (a tall object would cut through it)
    const double px = std::clamp(object.center.x(), plate->lo.x(), plate->hi.x());
    const double py = std::clamp(object.center.y(), plate->lo.y(), plate->hi.y());
    if (std::hypot(object.center.x() - px, object.center.y() - py) < r_obj) return true;
  }
  for (const auto& other : clutter) {
    if ((other.center - object.center).norm() < r_obj + other.half.norm()) return true;
  }
  return false;
}

/// The camera's image of `radiance` (the pixels' mean reflectance x cos(incidence)): gain, the
/// lens' vignetting, the image noise (its own random stream per row), quantised to 8 or 16 bits.
static cv::Mat exposeImage(const cv::Mat& radiance, const RenderSettings& s, const SensorIntrinsics& in, double light,
                           std::uint64_t seed, int capture_index) {
  const int width = in.width_px;
  const int height = in.height_px;
  const double scale = s.image_bits == 16 ? 257.0 : 1.0;
  const double max_value = s.image_bits == 16 ? 65535.0 : 255.0;
  const double gain = s.brightness_dn * scale / light;
  const double corner2 = std::max(in.cx_px * in.cx_px, (width - 1 - in.cx_px) * (width - 1 - in.cx_px)) +
                         std::max(in.cy_px * in.cy_px, (height - 1 - in.cy_px) * (height - 1 - in.cy_px));
  cv::Mat image(height, width, s.image_bits == 16 ? CV_16UC1 : CV_8UC1);
  for (int v = 0; v < height; ++v) {
    Rng rng(streamSeed(seed, kStreamImageRow + static_cast<std::uint64_t>(capture_index),
                       static_cast<std::uint64_t>(v)));
    const float* radiance_row = radiance.ptr<float>(v);
    for (int u = 0; u < width; ++u) {
      const double r2 = (u - in.cx_px) * (u - in.cx_px) + (v - in.cy_px) * (v - in.cy_px);
      const double vignette = 1.0 - s.vignetting * r2 / corner2;
      const double value = gain * radiance_row[u] * vignette + s.image_noise_dn * scale * rng.normal();
      const double q = std::clamp(std::round(value), 0.0, max_value);
      if (s.image_bits == 16) {
        image.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(q);
      } else {
        image.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(q);
      }
    }
  }
  return image;
}

RenderedCapture renderCapture(const Scene& scene, const RenderSettings& s, const SensorView& view,
                              std::uint64_t seed, int capture_index, const std::vector<TruthHole>& holes,
                              const Eigen::Vector2d& band_centre_px) {
  const SensorIntrinsics& in = view.intrinsics;
  const Eigen::Matrix3d& base_R_sensor = view.base_R_sensor;
  const Eigen::Vector3d& base_t_sensor = view.base_t_sensor;
  const int width = in.width_px;
  const int height = in.height_px;
  const int n_sub = std::max(1, s.supersample);
  const bool distorted = in.k1 != 0.0 || in.k2 != 0.0;
  std::vector<double> offsets(static_cast<std::size_t>(n_sub));
  for (int i = 0; i < n_sub; ++i) offsets[static_cast<std::size_t>(i)] = (i + 0.5) / n_sub - 0.5;
  const double inv_samples = 1.0 / (n_sub * n_sub);

  RenderedCapture out;
  const std::size_t n_pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  out.points.assign(n_pixels, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  out.in_hole.assign(n_pixels, 0);

  cutHoles(holes, width, height, out.in_hole);

  // Largest distorted radius^2 a ray can have (image corners plus half a pixel).
  const double x_far = (std::max(in.cx_px, width - 1 - in.cx_px) + 1.0) / in.fx_px;
  const double y_far = (std::max(in.cy_px, height - 1 - in.cy_px) + 1.0) / in.fy_px;
  const Undistorter undistorter(in, distorted ? 1.01 * (x_far * x_far + y_far * y_far) : 1.0);
  auto sensorRay = [&](double u, double v) -> Eigen::Vector3d {
    if (distorted) return undistorter.ray(u, v);
    return {(u - in.cx_px) / in.fx_px, (v - in.cy_px) / in.fy_px, 1.0};
  };

  // The band without depth: pixels whose distance from the line through band_centre_px at
  // depth_band_angle_deg to the rows is below half its width.
  const bool banded = s.depth_band_width_px > 0.0;
  const double band_angle = s.depth_band_angle_deg * calib::kPi / 180.0;
  const double band_nu = -std::sin(band_angle);  // the line's normal, in (u, v)
  const double band_nv = std::cos(band_angle);
  const double band_half = 0.5 * s.depth_band_width_px;
  auto inBand = [&](int u, int v) {
    return banded && std::abs(band_nu * (u - band_centre_px.x()) + band_nv * (v - band_centre_px.y())) < band_half;
  };

  const Eigen::Vector3d stretch = s.depth_scale * s.sensor_stretch;
  const bool stretched = stretch != Eigen::Vector3d::Ones();
  const double light = scene.print.light;
  const double dark = scene.print.dark;
  const double contrast = std::max(1e-9, light - dark);
  cv::Mat radiance(height, width, CV_32FC1);
  for (int v = 0; v < height; ++v) {
    Rng rng(streamSeed(seed, kStreamDepthRow + static_cast<std::uint64_t>(capture_index),
                       static_cast<std::uint64_t>(v)));
    float* radiance_row = radiance.ptr<float>(v);
    for (int u = 0; u < width; ++u) {
      double sum_radiance = 0.0;
      double sum_reflectance = 0.0;
      double t_min = kInf;
      double t_max = -kInf;
      for (int sj = 0; sj < n_sub; ++sj) {
        for (int si = 0; si < n_sub; ++si) {
          const Eigen::Vector3d ray = base_R_sensor * sensorRay(u + offsets[static_cast<std::size_t>(si)],
                                                                 v + offsets[static_cast<std::size_t>(sj)]);
          const Hit hit = scene.intersect(base_t_sensor, ray);
          if (hit.surface == Surface::none) continue;
          sum_radiance += hit.reflectance * hit.cos_incidence;
          sum_reflectance += hit.reflectance;
          // The ray's z in the sensor frame is 1, so t is the depth (sensor z) of the hit.
          t_min = std::min(t_min, hit.t);
          t_max = std::max(t_max, hit.t);
        }
      }
      radiance_row[u] = static_cast<float>(sum_radiance * inv_samples);

      // The same draws for every pixel, so that one option never shifts another's noise.
      const double n_depth = rng.normal();
      const double p_drop = rng.uniform();
      const double p_fly = rng.uniform();
      const double a_fly = rng.uniform();
      const std::size_t idx = static_cast<std::size_t>(v) * width + u;
      if (out.in_hole[idx] || inBand(u, v)) continue;
      const Eigen::Vector3d ray_sensor = sensorRay(u, v);
      const Hit centre = scene.intersect(base_t_sensor, base_R_sensor * ray_sensor);
      if (centre.surface == Surface::none) continue;
      const double darkness = std::clamp((light - sum_reflectance * inv_samples) / contrast, 0.0, 1.0);
      // Dark print starves the camera, light print saturates it: each adds dropouts in proportion
      // to its share of the pixel. One draw for all, so that with light dropouts at 0 the sum and
      // every pixel's outcome are exactly what they were without them.
      if (p_drop < s.dropout_fraction + s.dark_dropout_fraction * darkness +
                       s.light_dropout_fraction * (1.0 - darkness)) {
        continue;
      }
      double depth = centre.t;
      if (t_max - t_min > s.flying_pixel_min_step_mm && p_fly < s.flying_pixel_fraction) {
        depth = t_min + (0.15 + 0.7 * a_fly) * (t_max - t_min);  // mixed fore- and background
      }
      Eigen::Vector3d p = ray_sensor * depth;
      const double sigma = s.depth_noise_mm * (1.0 + (s.dark_depth_noise_factor - 1.0) * darkness);
      p += (sigma * n_depth / p.norm()) * p;  // noise along the viewing ray
      if (stretched) p = stretch.cwiseProduct(p);  // the sensor's own metric error
      out.points[idx] = p.cast<float>();
    }
  }

  if (s.blur_sigma_px > 0.0) cv::GaussianBlur(radiance, radiance, cv::Size(0, 0), s.blur_sigma_px);
  out.image = exposeImage(radiance, s, in, light, seed, capture_index);
  return out;
}

}  // namespace gantrycal::pipeline::sim
