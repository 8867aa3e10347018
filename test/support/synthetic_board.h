#pragma once
// A small synthetic capture for the stage tests (the simulator in gantrycal::pipeline makes full
// datasets; this one is self-contained so the filters/ tests do not depend on it): a pinhole
// sensor looking along +Z at a board in front of a table, an anti-aliased image of the board's
// print and an organized cloud (mm) with depth noise along the rays, NaN holes and flying pixels.
#include <gantrycal/calib/board.h>
#include <gantrycal/filters/plane_segmentation.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace gantrycal::test {

struct SyntheticScene {
  int width = 1280;
  int height = 1024;
  double f_px = 1740.0;  // 400 mm / 0.23 mm per px
  double cx = 639.5, cy = 511.5;

  calib::Board board = calib::Board::chessboard(7, 9, 20.0);
  bool light_on_dark = false;
  double circle_radius_ratio = 0.3;  // of spacing (symmetric); asymmetric uses 0.2
  double margin_markers = 1.5;       // board border around the marker grid, in spacings

  /// sensor_T_board: p_sensor = R p_board + t; board x along cols, y along rows, z away from the
  /// sensor; t = marker [0, 0].
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d(-80.0, -60.0, 400.0);

  /// Table: the plane z = table_z_mm behind the board (fronto-parallel), or the board's own plane
  /// when sheet_on_table.
  double table_z_mm = 480.0;
  bool sheet_on_table = false;

  double depth_sigma_mm = 0.0;
  double image_sigma = 0.5;  // grey levels of 255
  double blur_sigma_px = 0.6;
  struct Hole { double u, v, radius; };
  std::vector<Hole> holes;
  bool flying_pixels = false;
  unsigned seed = 7;
};

struct SyntheticCapture {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud;
  cv::Mat image;  // CV_8UC1
  std::vector<Eigen::Vector2d> true_uv;    // canonical-as-rendered order: index r * cols + c
  std::vector<Eigen::Vector3d> true_xyz;
  filters::BoardPlane true_plane;
  std::vector<std::uint8_t> on_board;      // per pixel
};

inline Eigen::Matrix3d rotationXYZdeg(double rx, double ry, double rz) {
  const double d = M_PI / 180.0;
  return (Eigen::AngleAxisd(rz * d, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(ry * d, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rx * d, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

namespace detail_synth {
/// 1 = light, 0 = dark print at board coordinates (x, y) mm; -1 outside the board.
inline int printAt(const SyntheticScene& s, double x, double y) {
  const calib::Board& b = s.board;
  const double sp = b.spacing_mm;
  const bool asym = b.pattern == calib::Pattern::asymmetric_circles;
  const double w = (b.cols - 1) * sp + (asym ? 0.5 * sp : 0.0);
  const double h = (b.rows - 1) * (asym ? 0.5 * sp : sp);
  const double m = s.margin_markers * sp;
  if (x < -m || y < -m || x > w + m || y > h + m) return -1;
  bool dark = false;
  if (b.pattern == calib::Pattern::chessboard) {
    const double i = std::floor(x / sp), j = std::floor(y / sp);
    if (i >= -1 && i <= b.cols - 1 && j >= -1 && j <= b.rows - 1)
      dark = (static_cast<long>(i + j) % 2 + 2) % 2 == 0;
  } else if (b.pattern == calib::Pattern::circles) {
    const double c = std::round(x / sp), r = std::round(y / sp);
    if (c >= 0 && c < b.cols && r >= 0 && r < b.rows)
      dark = std::hypot(x - c * sp, y - r * sp) <= s.circle_radius_ratio * sp;
  } else {
    const double rho = 0.2 * sp;
    const double r = std::round(y / (0.5 * sp));
    for (double rr = r - 1; rr <= r + 1 && !dark; ++rr) {
      if (rr < 0 || rr >= b.rows) continue;
      const double off = (static_cast<long>(rr) % 2) * 0.5 * sp;
      const double c = std::round((x - off) / sp);
      if (c >= 0 && c < b.cols) dark = std::hypot(x - off - c * sp, y - rr * 0.5 * sp) <= rho;
    }
  }
  if (s.light_on_dark) dark = !dark;
  return dark ? 0 : 1;
}
}  // namespace detail_synth

inline SyntheticCapture renderScene(const SyntheticScene& s) {
  SyntheticCapture out;
  const Eigen::Vector3d n_away = s.R.col(2);  // board normal away from the sensor
  out.true_plane.normal = -n_away;
  out.true_plane.offset_mm = n_away.dot(s.t);  // -n.t with n = -n_away
  const Eigen::Matrix3d Rt = s.R.transpose();

  auto boardHit = [&](double u, double v, double& depth, Eigen::Vector2d& b) {
    const Eigen::Vector3d ray((u - s.cx) / s.f_px, (v - s.cy) / s.f_px, 1.0);
    const double denom = n_away.dot(ray);
    if (std::abs(denom) < 1e-12) return false;
    const double lambda = n_away.dot(s.t) / denom;
    const Eigen::Vector3d pb = Rt * (lambda * ray - s.t);
    b = pb.head<2>();
    depth = lambda;
    return lambda > 0;
  };

  cv::Mat img(s.height, s.width, CV_32FC1);
  out.cloud.reset(new pcl::PointCloud<pcl::PointXYZ>(static_cast<std::uint32_t>(s.width), static_cast<std::uint32_t>(s.height)));
  out.cloud->is_dense = false;
  out.on_board.assign(static_cast<std::size_t>(s.width * s.height), 0);
  std::mt19937 rng(s.seed);
  std::normal_distribution<double> depth_noise(0.0, std::max(1e-12, s.depth_sigma_mm));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double lo = 25.0, hi = 230.0, table_grey = 120.0;
  for (int v = 0; v < s.height; ++v)
    for (int u = 0; u < s.width; ++u) {
      double depth = 0;
      Eigen::Vector2d b = Eigen::Vector2d::Zero();
      const bool hit = boardHit(u, v, depth, b);
      const int centre = hit ? detail_synth::printAt(s, b.x(), b.y()) : -1;
      const bool board_px = centre >= 0 || (s.sheet_on_table && hit);
      double grey = table_grey;
      if (hit) {
        // Coverage: corners + centre; 8 x 8 sub-samples where they disagree (an edge).
        Eigen::Vector2d bu = b, bv = b;
        double d1;
        boardHit(u + 1, v, d1, bu);
        boardHit(u, v + 1, d1, bv);
        const Eigen::Vector2d ju = bu - b, jv = bv - b;
        int probe[4];
        const double cs[4][2] = {{-0.5, -0.5}, {0.5, -0.5}, {-0.5, 0.5}, {0.5, 0.5}};
        bool uniform = true;
        for (int k = 0; k < 4; ++k) {
          const Eigen::Vector2d q = b + cs[k][0] * ju + cs[k][1] * jv;
          probe[k] = detail_synth::printAt(s, q.x(), q.y());
          if (probe[k] != centre) uniform = false;
        }
        if (uniform) {
          if (centre >= 0) grey = centre ? hi : lo;
        } else {
          double acc = 0;
          for (int i = 0; i < 8; ++i)
            for (int j = 0; j < 8; ++j) {
              const Eigen::Vector2d q = b + ((i + 0.5) / 8.0 - 0.5) * ju + ((j + 0.5) / 8.0 - 0.5) * jv;
              const int p = detail_synth::printAt(s, q.x(), q.y());
              acc += p < 0 ? table_grey : (p ? hi : lo);
            }
          grey = acc / 64.0;
        }
      }
      img.at<float>(v, u) = static_cast<float>(grey);
      const Eigen::Vector3d ray((u - s.cx) / s.f_px, (v - s.cy) / s.f_px, 1.0);
      double z = 0;
      if (centre >= 0 || (s.sheet_on_table && hit)) {
        z = depth;
        out.on_board[static_cast<std::size_t>(v * s.width + u)] = centre >= 0 ? 1 : 0;
      } else {
        z = s.table_z_mm;
      }
      (void)board_px;
      if (s.depth_sigma_mm > 0) z += depth_noise(rng);
      pcl::PointXYZ& p = out.cloud->at(u, v);
      p.x = static_cast<float>(ray.x() * z);
      p.y = static_cast<float>(ray.y() * z);
      p.z = static_cast<float>(z);
    }
  // Flying pixels: at the board's border, depths halfway to the table.
  if (s.flying_pixels && !s.sheet_on_table) {
    for (int v = 1; v + 1 < s.height; ++v)
      for (int u = 1; u + 1 < s.width; ++u) {
        const auto i = static_cast<std::size_t>(v * s.width + u);
        if (out.on_board[i] && (!out.on_board[i - 1] || !out.on_board[i + 1])) {
          pcl::PointXYZ& p = out.cloud->at(u, v);
          const double z = 0.5 * (p.z + s.table_z_mm);
          const double k = z / p.z;
          p.x = static_cast<float>(p.x * k); p.y = static_cast<float>(p.y * k); p.z = static_cast<float>(z);
        }
      }
  }
  for (const auto& hole : s.holes)
    for (int v = std::max(0, static_cast<int>(hole.v - hole.radius)); v <= std::min(s.height - 1, static_cast<int>(hole.v + hole.radius) + 1); ++v)
      for (int u = std::max(0, static_cast<int>(hole.u - hole.radius)); u <= std::min(s.width - 1, static_cast<int>(hole.u + hole.radius) + 1); ++u)
        if (std::hypot(u - hole.u, v - hole.v) <= hole.radius) out.cloud->at(u, v) = pcl::PointXYZ(nan, nan, nan);

  if (s.blur_sigma_px > 0) cv::GaussianBlur(img, img, cv::Size(0, 0), s.blur_sigma_px);
  if (s.image_sigma > 0) {
    std::normal_distribution<float> grey_noise(0.0f, static_cast<float>(s.image_sigma));
    for (int v = 0; v < s.height; ++v)
      for (int u = 0; u < s.width; ++u) img.at<float>(v, u) += grey_noise(rng);
  }
  img.convertTo(out.image, CV_8U);

  // Truth: the markers' projections and sensor positions.
  const calib::Board& bp = s.board;
  const int count = bp.markerCount();
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector2d b = bp.position(i);
    const Eigen::Vector3d p = s.R * Eigen::Vector3d(b.x(), b.y(), 0.0) + s.t;
    out.true_xyz.push_back(p);
    out.true_uv.emplace_back(s.f_px * p.x() / p.z() + s.cx, s.f_px * p.y() / p.z() + s.cy);
  }
  return out;
}

}  // namespace gantrycal::test
