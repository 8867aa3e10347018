// The simulator: options, presets, the scene's geometry and its checks, contacts, and the writing
// of dataset.yaml, the captures and truth.yaml. Rendering: simulator_render.cpp.
#include "simulator_scene.h"
#include "simulator_text.h"

#include <gantrycal/filters/charuco_board.h>
#include <gantrycal/filters/ply_reader.h>
#include <gantrycal/pipeline/simulator.h>

#include <opencv2/aruco/charuco.hpp>
#include <gantrycal/filters/image_io.h>
#include <gantrycal/filters/pcd_writer.h>
#include <pcl/point_types.h>
#include <spdlog/spdlog.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace gantrycal::pipeline {
namespace fs = std::filesystem;
using calib::kPi;

namespace {

using sim::bad;
using sim::fmtNumber;
using sim::fmtVector;

/// Degrees to radians as d * pi / 180 (not d * (pi / 180): the same bits as the datasets made so far).
double deg(double d) { return d * kPi / 180.0; }

Eigen::Matrix3d rotX(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); }
Eigen::Matrix3d rotY(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d rotZ(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

/// The option values on their own (the scene's geometry is checked by buildGeometry()): the
/// parameter table's checks, and whether the ChArUco dictionary has markers enough.
void checkValues(const SimulatorOptions& o) {
  checkSimulatorParameters(o);
  const calib::Board board = simulatedBoard(o);
  if (board.pattern == calib::Pattern::charuco) {
    const auto dict = filters::arucoDictionary(board);
    const int needed = board.squares_x * board.squares_y / 2;
    if (dict->bytesList.rows < needed) {
      bad("dictionary " + board.dictionary + " has " + std::to_string(dict->bytesList.rows) +
          " markers; a board of " + std::to_string(board.squares_x) + " x " + std::to_string(board.squares_y) +
          " squares needs " + std::to_string(needed) + ": choose a larger dictionary or fewer squares");
    }
  }
}

/// The gantry's true axes as columns: physical position = M * reported position.
Eigen::Matrix3d gantryMatrix(const SimulatorOptions& o) {
  const Eigen::Vector3d s = Eigen::Vector3d::Ones() + 1e-6 * o.gantry_scale_error_ppm;
  const double xy = deg(o.gantry_nonorthogonality_deg.x());
  const double xz = deg(o.gantry_nonorthogonality_deg.y());
  const double yz = deg(o.gantry_nonorthogonality_deg.z());
  Eigen::Matrix3d m;
  m.col(0) = Eigen::Vector3d(1.0, 0.0, 0.0) * s.x();
  m.col(1) = Eigen::Vector3d(std::sin(xy), std::cos(xy), 0.0) * s.y();
  m.col(2) = Eigen::Vector3d(std::sin(xz), std::sin(yz), std::sqrt(1.0 - std::sin(xz) * std::sin(xz) -
                                                                     std::sin(yz) * std::sin(yz))) * s.z();
  return m;
}

std::string captureName(const Eigen::Vector3d& move) {
  static const char* axes[3] = {"x", "y", "z"};
  int nonzero = 0;
  int axis = 0;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(move[a]) > 1e-9) {
      ++nonzero;
      axis = a;
    }
  }
  if (nonzero != 1) return "";
  return std::string(axes[axis]) + (move[axis] < 0 ? "_neg" : "");
}

/// SimulatorOptions' C axis as truth: the direction (tan TX, tan TY, 1) normalized, the offset
/// without its part along it.
TruthCAxis simulatedCAxis(const SimulatorOptions& o) {
  TruthCAxis axis;
  axis.direction = Eigen::Vector3d(std::tan(o.c_tilt_deg.x() * kPi / 180.0), std::tan(o.c_tilt_deg.y() * kPi / 180.0),
                                   1.0)
                       .normalized();
  axis.tcp_offset_mm = o.c_offset_mm - axis.direction * axis.direction.dot(o.c_offset_mm);
  axis.encoder_scale = o.c_encoder_scale;
  return axis;
}

/// The scene and the poses, without clutter: what every check needs.
struct Geometry {
  SensorIntrinsics intrinsics;
  Eigen::Matrix3d tool_R_sensor = Eigen::Matrix3d::Identity();
  Eigen::Vector3d tool_t_sensor = Eigen::Vector3d::Zero();
  Eigen::Matrix3d gantry = Eigen::Matrix3d::Identity();
  Board board;
  sim::Scene scene;
  std::vector<std::string> ids;
  std::vector<Eigen::Vector3d> robot_reported;
  std::vector<Eigen::Vector3d> robot_true;
  std::vector<Eigen::Vector3d> markers_base;
  std::vector<std::vector<Eigen::Vector3d>> markers_sensor;  ///< [capture][marker]
  std::vector<std::vector<Eigen::Vector2d>> markers_uv;
  Eigen::Vector3d board_centre = Eigen::Vector3d::Zero();  ///< the centre of the board's top, base

  /// The sensor after C (--c-axis after_c): the axis it turns about, and each capture's reading.
  std::optional<TruthCAxis> turning;
  std::vector<double> c_deg;  ///< per capture (0 without `turning`)

  /// The sensor's rotation in base at capture k: tool_R_sensor, turned by C when the sensor is
  /// after it (calib/c_axis/sensor_after_c.h (1), base_R_tool = I).
  Eigen::Matrix3d sensorR(std::size_t k) const {
    return turning ? Eigen::Matrix3d(turning->turnAt(c_deg[k]) * tool_R_sensor) : tool_R_sensor;
  }
  /// The sensor's origin from the TCP's position at C = 0: t, or a + Rot (t - a) after C
  /// (a = -tcp offset).
  Eigen::Vector3d sensorOffset(std::size_t k) const {
    if (!turning) return tool_t_sensor;
    const Eigen::Vector3d a = -turning->tcp_offset_mm;
    return a + turning->turnAt(c_deg[k]) * (tool_t_sensor - a);
  }
  Eigen::Vector3d sensorOrigin(std::size_t k) const { return robot_true[k] + sensorOffset(k); }
  /// A base point in capture k's sensor frame: p_sensor = R_k^T (p_base - origin_k).
  Eigen::Vector3d toSensor(std::size_t k, const Eigen::Vector3d& p_base) const {
    // A matrix, not an expression: the same arithmetic as the rotation transposed before C.
    const Eigen::Matrix3d sensor_R_base = sensorR(k).transpose();
    return sensor_R_base * (p_base - sensorOrigin(k));
  }
};

SensorIntrinsics intrinsicsOf(const SimulatorOptions& o) {
  SensorIntrinsics in;
  in.width_px = o.width_px;
  in.height_px = o.height_px;
  in.fx_px = o.fx_px.value_or(1.328125 * o.width_px);
  in.fy_px = o.fy_px.value_or(in.fx_px);
  in.cx_px = o.cx_px.value_or(0.5 * (o.width_px - 1));
  in.cy_px = o.cy_px.value_or(0.5 * (o.height_px - 1));
  in.k1 = o.k1;
  in.k2 = o.k2;
  return in;
}

/// The radial model must be one-to-one over the image, or back-projection has no unique answer.
void checkDistortion(const SensorIntrinsics& in) {
  if (in.k1 == 0.0 && in.k2 == 0.0) return;
  const double xc = std::max(in.cx_px, in.width_px - 1 - in.cx_px) / in.fx_px;
  const double yc = std::max(in.cy_px, in.height_px - 1 - in.cy_px) / in.fy_px;
  const double rd_corner = std::hypot(xc, yc);
  double r = 0.0;
  for (int i = 1; i <= 4000; ++i) {
    r = 3.0 * rd_corner * i / 4000.0;
    const double r2 = r * r;
    if (1.0 + 3.0 * in.k1 * r2 + 5.0 * in.k2 * r2 * r2 <= 0.05) break;
    if (r * (1.0 + in.k1 * r2 + in.k2 * r2 * r2) >= rd_corner * 1.02) return;
  }
  bad("radial distortion k1 = " + fmtNumber(in.k1) + ", k2 = " + fmtNumber(in.k2) +
      " folds over inside the image (the corners cannot be undistorted); use smaller |k1| and |k2|");
}

sim::PrintedPattern printOf(const SimulatorOptions& o) {
  sim::PrintedPattern p;
  p.board = printedBoard(o);
  p.polarity = o.print;
  p.dark = o.dark_reflectance;
  p.light = o.light_reflectance;
  if (p.board.pattern == calib::Pattern::charuco) {
    const calib::Board& b = p.board;
    const auto board = filters::makeCharucoBoard(b);
    // OpenCV 4.6 lays ChArUco object points with y growing down the drawn image (a marker's
    // corner 0, its top-left in the image, has the smallest y); the texture relies on it.
    const auto& first = board->objPoints.at(0);
    if (!(first[0].y < first[3].y)) {
      throw std::logic_error("this OpenCV lays ChArUco object points with y up; the simulator expects y down");
    }
    // The markers' positions are calib::Board's; they must be OpenCV's chessboard corners.
    for (std::size_t i = 0; i < board->chessboardCorners.size(); ++i) {
      const auto& c = board->chessboardCorners[i];
      if ((b.position(static_cast<int>(i)) - Eigen::Vector2d(c.x, c.y)).norm() > 1e-4 * b.square_mm) {
        throw std::logic_error("simulator: calib::Board's ChArUco corner positions differ from OpenCV's");
      }
    }
    const int px_per_square = std::max(8, static_cast<int>(std::lround(b.square_mm * o.charuco_texels_per_mm)));
    board->draw(cv::Size(b.squares_x * px_per_square, b.squares_y * px_per_square), p.charuco_texture, 0, 1);
    p.texels_per_mm = px_per_square / b.square_mm;
  } else {
    p.circle_radius = 0.5 * circleDiameterMm(o) * o.print_scale;
  }
  return p;
}

void projectMarkers(const SimulatorOptions& o, Geometry& g);
void checkMarkerOrder(const Geometry& g);

/// The sensor after C: the origin and the first move captured again at every
/// c_capture_angles_deg, the robot moved so that the sensor's origin is where it is at C = 0
/// (reported = that stop's + M^-1 (t - offset(C))), then the origin at every c_still_angles_deg
/// unmoved; each capture's reading in g.c_deg.
void addTurnedCaptures(const SimulatorOptions& o, Geometry& g) {
  if (o.eye_to_hand) {
    bad("--c-axis after_c turns a sensor on the head; in eye-to-hand (--mounting eye_to_hand) it is fixed");
  }
  g.turning = simulatedCAxis(o);
  g.turning->sensor_after = true;
  const Eigen::Matrix3d gantry_inverse = g.gantry.inverse();
  const std::size_t stops = std::min<std::size_t>(g.ids.size(), 2);  // the origin and the first move
  for (const double c : o.c_capture_angles_deg) {
    for (std::size_t k = 0; k < stops; ++k) {
      g.ids.push_back("c" + fmtNumber(c) + (k == 0 ? "" : "_" + g.ids[k]));
      g.c_deg.push_back(c);
      const std::size_t turned = g.ids.size() - 1;
      g.robot_reported.push_back(g.robot_reported[k] +
                                 gantry_inverse * (g.tool_t_sensor - g.sensorOffset(turned)));
    }
  }
  // The origin again at the origin's robot position, C turned: the sensor swings about the axis.
  for (const double c : o.c_still_angles_deg) {
    g.ids.push_back("c" + fmtNumber(c) + "_still");
    g.c_deg.push_back(c);
    g.robot_reported.push_back(g.robot_reported.front());
  }
}
void placePlate(const SimulatorOptions& o, Geometry& g);

/// Builds the geometry and checks it: the sensor looks down from above the board, every marker
/// projects inside every image, the grid runs along +u / +v in the first image.
Geometry buildGeometry(const SimulatorOptions& o) {
  checkValues(o);
  Geometry g;
  g.intrinsics = intrinsicsOf(o);
  checkDistortion(g.intrinsics);
  g.board = simulatedBoard(o);
  // Looking straight down: sensor x = base +X (image +u), y = base -Y (image +v), z = base -Z.
  const Eigen::Matrix3d straight_down = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  g.tool_R_sensor = straight_down * rotX(deg(o.sensor_tilt_deg.x())) * rotY(deg(o.sensor_tilt_deg.y())) *
                    rotZ(deg(o.sensor_tilt_deg.z()));
  g.tool_t_sensor = o.tool_t_sensor_mm;
  g.gantry = gantryMatrix(o);

  // Captures: ids, reported and true TCP positions. eye_to_hand: the sensor stays where the
  // head's first capture puts it, every view at that one pose (no robot noise: nothing moves).
  std::set<std::string> used{"origin"};
  if (o.eye_to_hand) {
    for (int k = 0; k < o.views; ++k) {
      g.ids.push_back("view" + std::to_string(k + 1));
      g.robot_reported.push_back(o.robot_origin_mm);
    }
  } else {
    g.ids.push_back("origin");
    g.robot_reported.push_back(o.robot_origin_mm);
  }
  for (std::size_t i = 0; i < (o.eye_to_hand ? 0 : o.moves_mm.size()); ++i) {
    std::string id = captureName(o.moves_mm[i]);
    if (id.empty() || used.count(id)) id = "m" + std::to_string(i + 1);
    used.insert(id);
    g.ids.push_back(id);
    g.robot_reported.push_back(o.robot_origin_mm + o.moves_mm[i]);
  }
  g.c_deg.assign(g.ids.size(), 0.0);
  if (o.c_axis && o.c_sensor_after) addTurnedCaptures(o, g);
  sim::Rng robot_rng(sim::streamSeed(o.seed, sim::kStreamRobot));
  std::vector<Eigen::Vector3d> robot_nominal;
  for (const auto& q : g.robot_reported) {
    robot_nominal.push_back(g.gantry * q);
    Eigen::Vector3d noise;
    for (int a = 0; a < 3; ++a) noise[a] = o.robot_noise_mm * robot_rng.normal();
    g.robot_true.push_back(robot_nominal.back() + (o.eye_to_hand ? Eigen::Vector3d::Zero() : noise));
  }

  // The scene: table, board centred below the mean of the optical axes (nominal poses).
  sim::Scene& s = g.scene;
  s.table_z = o.table_z_mm;
  s.top_z = o.table_z_mm + o.board_thickness_mm;
  s.table_reflectance = o.table_reflectance;
  s.print = printOf(o);
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < robot_nominal.size(); ++k) {
    const Eigen::Vector3d axis = g.sensorR(k).col(2);
    const Eigen::Vector3d origin = robot_nominal[k] + g.sensorOffset(k);
    if (origin.z() < s.top_z + 20.0) {
      bad("the sensor (at base z " + fmtNumber(origin.z()) + " mm) is not above the board top (z " +
          fmtNumber(s.top_z) + " mm); raise the robot (--robot-origin, --move) or lower the table (--table-z)");
    }
    const Eigen::Vector3d hit = origin + axis * ((s.top_z - origin.z()) / axis.z());
    centre += hit.head<2>();
  }
  centre /= static_cast<double>(robot_nominal.size());
  centre += o.board_offset_mm;
  const double theta = deg(o.board_rotation_deg);
  s.ex = Eigen::Vector3d(std::cos(theta), std::sin(theta), 0.0);
  s.ey = Eigen::Vector3d(std::sin(theta), -std::cos(theta), 0.0);
  const Eigen::Vector4d printed = s.print.printedBounds();
  s.board_box = printed + Eigen::Vector4d(-o.board_margin_mm, -o.board_margin_mm, o.board_margin_mm, o.board_margin_mm);
  const Eigen::Vector2d box_centre(0.5 * (s.board_box[0] + s.board_box[2]), 0.5 * (s.board_box[1] + s.board_box[3]));
  g.board_centre = Eigen::Vector3d(centre.x(), centre.y(), s.top_z);
  s.board_origin = g.board_centre - box_centre.x() * s.ex - box_centre.y() * s.ey;

  projectMarkers(o, g);
  checkMarkerOrder(g);
  placePlate(o, g);
  return g;
}

/// Every marker in base, in each sensor frame and in each image; each must be in view.
void projectMarkers(const SimulatorOptions& o, Geometry& g) {
  const sim::Scene& s = g.scene;
  const int n_markers = s.print.markerCount();
  for (int i = 0; i < n_markers; ++i) g.markers_base.push_back(s.boardToBase(s.print.markerXY(i)));
  const double margin = o.view_margin_px.value_or(0.008 * o.width_px);
  for (std::size_t k = 0; k < g.robot_true.size(); ++k) {
    std::vector<Eigen::Vector3d> in_sensor;
    std::vector<Eigen::Vector2d> in_image;
    std::vector<std::string> outside;
    for (int i = 0; i < n_markers; ++i) {
      // p_base = r_k + R p_sensor + t  =>  p_sensor = R^T (p_base - r_k - t).
      const Eigen::Vector3d p = g.toSensor(k, g.markers_base[static_cast<std::size_t>(i)]);
      const Eigen::Vector2d uv = projectToImage(g.intrinsics, p);
      in_sensor.push_back(p);
      in_image.push_back(uv);
      const bool inside = p.z() > 0.0 && uv.x() >= margin && uv.y() >= margin &&
                          uv.x() <= o.width_px - 1 - margin && uv.y() <= o.height_px - 1 - margin;
      if (!inside) outside.push_back(g.board.marker(i).toString());
    }
    if (!outside.empty()) {
      std::string list;
      for (std::size_t j = 0; j < outside.size() && j < 5; ++j) list += (j ? ", " : "") + outside[j];
      if (outside.size() > 5) list += ", ...";
      bad(std::to_string(outside.size()) + " markers (" + list + ") fall outside the image (margin " +
          fmtNumber(margin) + " px) in capture '" + g.ids[k] + "' (robot " + fmtVector(g.robot_reported[k]) +
          "); make the board smaller (--spacing, --rows, --cols), the moves shorter (--move), or raise the sensor "
          "(--robot-origin Z)");
    }
    g.markers_sensor.push_back(std::move(in_sensor));
    g.markers_uv.push_back(std::move(in_image));
  }
}

/// The spec's marker order: in the first image, columns grow along +u and rows along +v.
void checkMarkerOrder(const Geometry& g) {
  const auto& uv0 = g.markers_uv.front();
  const int rows = g.board.rows;
  const int cols = g.board.cols;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const Eigen::Vector2d here = uv0[static_cast<std::size_t>(r * cols + c)];
      if (c + 1 < cols) {
        const Eigen::Vector2d step = uv0[static_cast<std::size_t>(r * cols + c + 1)] - here;
        if (!(step.x() > std::abs(step.y()))) throw std::logic_error("simulator: grid columns do not run along +u");
      }
      if (r + 1 < rows) {
        const Eigen::Vector2d step = uv0[static_cast<std::size_t>((r + 1) * cols + c)] - here;
        if (!(step.y() > 0.0 && (g.board.pattern == calib::Pattern::asymmetric_circles || step.y() > std::abs(step.x())))) {
          throw std::logic_error("simulator: grid rows do not run along +v");
        }
      }
    }
  }
}

/// Warnings for captures in which the board's outline leaves the image (its markers are all in
/// view, but detectors that need the plain rim around the pattern may fail).
void warnBoardOutline(const Geometry& g, double margin, std::vector<std::string>& warnings) {
  const auto& box = g.scene.board_box;
  for (std::size_t k = 0; k < g.robot_true.size(); ++k) {
    for (const auto& [x, y] : {std::pair{box[0], box[1]}, std::pair{box[2], box[1]}, std::pair{box[0], box[3]},
                               std::pair{box[2], box[3]}}) {
      const Eigen::Vector3d p = g.toSensor(k, g.scene.boardToBase({x, y}));
      const Eigen::Vector2d uv = projectToImage(g.intrinsics, p);
      if (uv.x() < margin || uv.y() < margin || uv.x() > g.intrinsics.width_px - 1 - margin ||
          uv.y() > g.intrinsics.height_px - 1 - margin) {
        warnings.push_back("the board's edge comes within " + fmtNumber(margin) +
                           " px of the image border in capture '" + g.ids[k] +
                           "' (all markers are in view); a smaller board or shorter moves keep its rim in view");
        break;
      }
    }
  }
}

/// A warning when the plate is out of view in every capture (it then changes nothing).
void warnPlateOutOfView(const Geometry& g, std::vector<std::string>& warnings) {
  if (!g.scene.plate) return;
  const sim::PlateBox& p = *g.scene.plate;
  const auto& in = g.intrinsics;
  for (std::size_t k = 0; k < g.robot_true.size(); ++k) {
    for (const double fx : {0.0, 0.5, 1.0}) {
      for (const double fy : {0.0, 0.5, 1.0}) {
        const Eigen::Vector3d top(p.lo.x() + fx * (p.hi.x() - p.lo.x()), p.lo.y() + fy * (p.hi.y() - p.lo.y()), p.hi.z());
        const Eigen::Vector3d q = g.toSensor(k, top);
        if (q.z() <= 0.0) continue;
        const Eigen::Vector2d uv = projectToImage(in, q);
        if (uv.x() >= 0 && uv.y() >= 0 && uv.x() <= in.width_px - 1 && uv.y() <= in.height_px - 1) return;
      }
    }
  }
  warnings.push_back("the plate is out of view in every capture, so it changes nothing; bring it nearer the board "
                     "(--plate DX,DY: its centre from the board's centre)");
}

/// The table area the first capture sees (base x y bounds, 5 % inside the image), for clutter.
Eigen::Vector4d viewedTable(const Geometry& g) {
  Eigen::Vector4d bounds(1e300, 1e300, -1e300, -1e300);
  const auto& in = g.intrinsics;
  const double mu = 0.05 * in.width_px;
  const double mv = 0.05 * in.height_px;
  for (std::size_t k = 0; k < 1; ++k) {
    for (const auto& [u, v] : {std::pair{mu, mv}, std::pair{in.width_px - 1.0 - mu, mv},
                               std::pair{mu, in.height_px - 1.0 - mv},
                               std::pair{in.width_px - 1.0 - mu, in.height_px - 1.0 - mv}}) {
      const Eigen::Vector3d ray = g.sensorR(k) * backProject(in, u, v);
      const Eigen::Vector3d o = g.sensorOrigin(k);
      const Eigen::Vector3d hit = o + ray * ((g.scene.table_z - o.z()) / ray.z());
      bounds[0] = std::min(bounds[0], hit.x());
      bounds[1] = std::min(bounds[1], hit.y());
      bounds[2] = std::max(bounds[2], hit.x());
      bounds[3] = std::max(bounds[3], hit.y());
    }
  }
  return bounds;
}

/// Whether every marker is still the first thing its ray from each capture meets.
bool markersVisible(const Geometry& g, const sim::Scene& scene) {
  for (std::size_t k = 0; k < g.robot_true.size(); ++k) {
    for (const auto& p : g.markers_sensor[k]) {
      const Eigen::Vector3d ray = g.sensorR(k) * (p / p.z());
      const sim::Hit hit = scene.intersect(g.sensorOrigin(k), ray);
      if (hit.surface != sim::Surface::board_top || std::abs(hit.t - p.z()) > 1e-6) return false;
    }
  }
  return true;
}

/// The markers whose ray from capture k's sensor meets something before the board's top.
std::vector<int> hiddenMarkers(const Geometry& g, const sim::Scene& scene, std::size_t k) {
  std::vector<int> hidden;
  for (std::size_t i = 0; i < g.markers_sensor[k].size(); ++i) {
    const Eigen::Vector3d& p = g.markers_sensor[k][i];
    const Eigen::Vector3d ray = g.sensorR(k) * (p / p.z());
    const sim::Hit hit = scene.intersect(g.sensorOrigin(k), ray);
    if (hit.surface != sim::Surface::board_top || std::abs(hit.t - p.z()) > 1e-6) hidden.push_back(static_cast<int>(i));
  }
  return hidden;
}

sim::PlateBox plateBox(const Geometry& g, const PlateOptions& plate) {
  sim::PlateBox box;
  const Eigen::Vector2d centre = g.board_centre.head<2>() + plate.offset_mm;
  const double top = g.scene.table_z + plate.top_mm;
  box.lo = Eigen::Vector3d(centre.x() - 0.5 * plate.size_mm.x(), centre.y() - 0.5 * plate.size_mm.y(),
                           top - kPlateThicknessMm);
  box.hi = Eigen::Vector3d(centre.x() + 0.5 * plate.size_mm.x(), centre.y() + 0.5 * plate.size_mm.y(), top);
  return box;
}

/// "--plate DX,DY,W,D,H" of `plate`.
std::string plateFlag(const PlateOptions& plate) {
  return "--plate " + fmtNumber(plate.offset_mm.x()) + "," + fmtNumber(plate.offset_mm.y()) + "," +
         fmtNumber(plate.size_mm.x()) + "," + fmtNumber(plate.size_mm.y()) + "," + fmtNumber(plate.top_mm);
}

/// The plate into the scene, refused when it is not below every sensor or hides a marker in any
/// capture; the refusal names the nearest offset (1 mm steps along base +-x, +-y, or away from
/// the board's centre) at which it hides none.
void placePlate(const SimulatorOptions& o, Geometry& g) {
  if (!o.plate) return;
  const PlateOptions& plate = *o.plate;
  g.scene.plate = plateBox(g, plate);
  for (std::size_t k = 0; k < g.robot_true.size(); ++k) {
    const double sensor_z = g.sensorOrigin(k).z();
    if (sensor_z < g.scene.plate->hi.z() + 20.0) {
      bad("the plate's top (base z " + fmtNumber(g.scene.plate->hi.z()) + " mm) is not below the sensor (z " +
          fmtNumber(sensor_z) + " mm) in capture '" + g.ids[k] + "'; lower it (" + plateFlag(plate) +
          ": H) or raise the robot (--robot-origin)");
    }
  }
  auto hides = [&](const sim::Scene& scene) {
    for (std::size_t k = 0; k < g.robot_true.size(); ++k) {
      if (!hiddenMarkers(g, scene, k).empty()) return true;
    }
    return false;
  };
  if (!hides(g.scene)) return;

  std::size_t worst = 0;
  std::vector<int> hidden;
  for (std::size_t k = 0; k < g.robot_true.size(); ++k) {
    std::vector<int> h = hiddenMarkers(g, g.scene, k);
    if (h.size() > hidden.size()) {
      hidden = std::move(h);
      worst = k;
    }
  }
  std::string list;
  for (std::size_t j = 0; j < hidden.size() && j < 5; ++j) list += (j ? ", " : "") + g.board.marker(hidden[j]).toString();
  if (hidden.size() > 5) list += ", ...";
  std::vector<Eigen::Vector2d> directions;
  if (plate.offset_mm.norm() > 1e-9) directions.push_back(plate.offset_mm.normalized());
  directions.insert(directions.end(), {Eigen::Vector2d::UnitX(), -Eigen::Vector2d::UnitX(), Eigen::Vector2d::UnitY(),
                                       -Eigen::Vector2d::UnitY()});
  std::string suggestion;
  sim::Scene trial = g.scene;
  for (int step_mm = 1; step_mm <= 1000 && suggestion.empty(); ++step_mm) {
    for (const Eigen::Vector2d& dir : directions) {
      PlateOptions moved = plate;
      moved.offset_mm = (plate.offset_mm + step_mm * dir).array().round().matrix();
      trial.plate = plateBox(g, moved);
      if (!hides(trial)) {
        suggestion = " (e.g. " + plateFlag(moved) + ")";
        break;
      }
    }
  }
  bad("the plate (" + plateFlag(plate) + ") hides " + std::to_string(hidden.size()) + " markers (" + list +
      ") in capture '" + g.ids[worst] + "'; a plate must leave every marker in view in every capture: move it off "
      "the board (DX, DY)" + suggestion + ", make it smaller (W, D) or lower it (H)");
}

void placeClutter(const SimulatorOptions& o, Geometry& g, std::vector<std::string>& warnings) {
  if (o.clutter_count == 0) return;
  sim::Rng rng(sim::streamSeed(o.seed, sim::kStreamClutter));
  const Eigen::Vector4d area = viewedTable(g);
  int placed = 0;
  for (int n = 0; n < o.clutter_count; ++n) {
    bool ok = false;
    for (int attempt = 0; attempt < 300 && !ok; ++attempt) {
      sim::ClutterObject c;
      c.cylinder = rng.uniform() < 0.4;
      if (c.cylinder) {
        const double radius = rng.uniform(8.0, 25.0);
        c.half = Eigen::Vector2d(radius, radius);
        c.height = rng.uniform(15.0, 70.0);
      } else {
        c.half = Eigen::Vector2d(rng.uniform(10.0, 30.0), rng.uniform(10.0, 30.0));
        c.height = rng.uniform(10.0, 60.0);
        c.rotation_rad = rng.uniform(0.0, kPi);
        c.cos_rotation = std::cos(c.rotation_rad);
        c.sin_rotation = std::sin(c.rotation_rad);
      }
      c.center = Eigen::Vector2d(rng.uniform(area[0], area[2]), rng.uniform(area[1], area[3]));
      c.reflectance = rng.uniform(0.15, 0.75);
      if (g.scene.overlaps(c, 8.0)) continue;
      g.scene.clutter.push_back(c);
      if (markersVisible(g, g.scene)) {
        ok = true;
      } else {
        g.scene.clutter.pop_back();
      }
    }
    if (ok) ++placed;
  }
  if (placed < o.clutter_count) {
    warnings.push_back("placed " + std::to_string(placed) + " of " + std::to_string(o.clutter_count) +
                       " clutter objects: the table in view has no more free room");
  }
}

/// Contacts spread over the board: its four corners first (bottom-left first, as in the paper),
/// then farthest-point sampling.
std::vector<int> chooseContacts(const Geometry& g, int count) {
  const int rows = g.board.rows;
  const int cols = g.board.cols;
  std::vector<int> chosen;
  for (const int i : {(rows - 1) * cols, cols - 1, 0, rows * cols - 1}) {
    if (static_cast<int>(chosen.size()) < count && std::find(chosen.begin(), chosen.end(), i) == chosen.end()) {
      chosen.push_back(i);
    }
  }
  while (static_cast<int>(chosen.size()) < count) {
    int best = -1;
    double best_distance = -1.0;
    for (int i = 0; i < rows * cols; ++i) {
      if (std::find(chosen.begin(), chosen.end(), i) != chosen.end()) continue;
      double nearest = 1e300;
      for (const int c : chosen) {
        nearest = std::min(nearest, (g.markers_base[static_cast<std::size_t>(i)] -
                                     g.markers_base[static_cast<std::size_t>(c)]).norm());
      }
      if (nearest > best_distance) {
        best_distance = nearest;
        best = i;
      }
    }
    chosen.push_back(best);
  }
  return chosen;
}

/// The markers touched: contacts (auto: spread over the board) and checks (auto: drawn at
/// random among the others), as marker indices.
std::pair<std::vector<int>, std::vector<int>> resolveTouches(const SimulatorOptions& o, const Geometry& g) {
  std::vector<int> contacts;
  if (o.contact_markers.empty()) {
    contacts = chooseContacts(g, o.contact_count);
  } else {
    for (const auto& m : o.contact_markers) contacts.push_back(g.board.index(m));
  }
  std::vector<int> checks;
  if (o.check_markers.empty()) {
    std::vector<int> rest;
    for (int i = 0; i < g.board.markerCount(); ++i) {
      if (std::find(contacts.begin(), contacts.end(), i) == contacts.end()) rest.push_back(i);
    }
    sim::Rng rng(sim::streamSeed(o.seed, sim::kStreamChecks));
    const int n_checks = std::min(o.check_count, static_cast<int>(rest.size()));
    for (int i = 0; i < n_checks; ++i) {
      const int j = i + rng.index(static_cast<int>(rest.size()) - i);
      std::swap(rest[static_cast<std::size_t>(i)], rest[static_cast<std::size_t>(j)]);
    }
    checks.assign(rest.begin(), rest.begin() + n_checks);
    std::sort(checks.begin(), checks.end());
  } else {
    for (const auto& m : o.check_markers) {
      const int i = g.board.index(m);
      if (std::find(contacts.begin(), contacts.end(), i) != contacts.end()) {
        bad("marker " + m.toString() + " is both a contact and a check; a check is never a contact");
      }
      checks.push_back(i);
    }
  }
  for (const auto& off : o.contact_offsets) {
    if (off.contact_number == 0 && std::find(contacts.begin(), contacts.end(), g.board.index(off.marker)) ==
                                       contacts.end() &&
        std::find(checks.begin(), checks.end(), g.board.index(off.marker)) == checks.end()) {
      bad("contact offset on marker " + off.marker.toString() +
          ": that marker is not touched; add it with --contact or --check, or use #N for the N-th contact");
    }
  }

  return {contacts, checks};
}

std::vector<TruthHole> chooseHoles(const SimulatorOptions& o, const Geometry& g, std::size_t k) {
  sim::Rng rng(sim::streamSeed(o.seed, sim::kStreamHoles + k));
  std::vector<TruthHole> holes;
  for (int i = 0; i < o.holes_per_capture; ++i) {
    TruthHole h;
    h.center_px = Eigen::Vector2d(rng.uniform(0.0, o.width_px - 1.0), rng.uniform(0.0, o.height_px - 1.0));
    h.radius_px = o.hole_radius_px * rng.uniform(0.6, 1.4);
    holes.push_back(h);
  }
  const int n_markers = static_cast<int>(g.markers_uv[k].size());
  std::vector<int> order(static_cast<std::size_t>(n_markers));
  for (int i = 0; i < n_markers; ++i) order[static_cast<std::size_t>(i)] = i;
  const int n_on = std::min(o.holes_on_markers_per_capture, n_markers);
  for (int i = 0; i < n_on; ++i) {  // partial Fisher-Yates: distinct markers
    const int j = i + rng.index(n_markers - i);
    std::swap(order[static_cast<std::size_t>(i)], order[static_cast<std::size_t>(j)]);
    TruthHole h;
    h.radius_px = std::max(3.0, o.hole_radius_px * rng.uniform(0.6, 1.4));
    const double du = rng.uniform(-0.25, 0.25) * h.radius_px;
    const double dv = rng.uniform(-0.25, 0.25) * h.radius_px;
    const auto marker = static_cast<std::size_t>(order[static_cast<std::size_t>(i)]);
    h.center_px = g.markers_uv[k][marker] + Eigen::Vector2d(du, dv);
    h.on_marker = true;
    holes.push_back(h);
  }
  return holes;
}

template <typename PointT>
pcl::PointCloud<PointT> makeCloud(const sim::RenderedCapture& r, float scale) {
  pcl::PointCloud<PointT> cloud(static_cast<std::uint32_t>(r.image.cols), static_cast<std::uint32_t>(r.image.rows));
  cloud.is_dense = false;
  const bool sixteen = r.image.depth() == CV_16U;
  for (int v = 0; v < r.image.rows; ++v) {
    for (int u = 0; u < r.image.cols; ++u) {
      const std::size_t idx = static_cast<std::size_t>(v) * r.image.cols + u;
      PointT& p = cloud.points[idx];
      p.x = r.points[idx].x() * scale;
      p.y = r.points[idx].y() * scale;
      p.z = r.points[idx].z() * scale;
      const double grey = sixteen ? r.image.at<std::uint16_t>(v, u) : r.image.at<std::uint8_t>(v, u);
      if constexpr (std::is_same_v<PointT, pcl::PointXYZI>) {
        p.intensity = static_cast<float>(grey);
      } else if constexpr (std::is_same_v<PointT, pcl::PointXYZRGB> || std::is_same_v<PointT, pcl::PointXYZRGBA>) {
        const auto g8 = static_cast<std::uint8_t>(sixteen ? std::lround(grey / 257.0) : grey);
        p.r = g8;
        p.g = g8;
        p.b = g8;
        if constexpr (std::is_same_v<PointT, pcl::PointXYZRGBA>) p.a = 255;
      }
    }
  }
  return cloud;
}

void prepareOutput(const fs::path& out_dir, bool overwrite) {
  std::error_code ec;
  if (fs::exists(out_dir, ec)) {
    if (!fs::is_directory(out_dir, ec)) {
      bad("OUT '" + out_dir.string() + "' exists and is not a folder; give a new or empty folder");
    }
    if (!fs::is_empty(out_dir, ec)) {
      if (!overwrite) {
        bad("OUT '" + out_dir.string() +
            "' is not empty; give a new or empty folder, or --force to replace the dataset in it");
      }
      // Replace only what a simulation writes.
      fs::remove(out_dir / "dataset.yaml", ec);
      fs::remove(out_dir / "truth.yaml", ec);
      const std::regex ours(R"(\d\d_.*\.(pcd|png))");
      if (fs::is_directory(out_dir / "captures", ec)) {
        std::vector<fs::path> doomed;
        for (const auto& entry : fs::directory_iterator(out_dir / "captures")) {
          if (entry.is_regular_file() && std::regex_match(entry.path().filename().string(), ours)) {
            doomed.push_back(entry.path());
          }
        }
        for (const auto& p : doomed) fs::remove(p, ec);
      }
    }
  }
  fs::create_directories(out_dir / "captures", ec);
  if (ec) throw std::runtime_error("cannot create " + (out_dir / "captures").string() + ": " + ec.message());
}

}  // namespace

void validateSimulatorOptions(const SimulatorOptions& options) {
  const Geometry g = buildGeometry(options);
  (void)resolveTouches(options, g);
}

namespace {

/// What the truth records before any capture is rendered: the options, the geometry, the
/// clutter and the touches (contact noise and injected offsets drawn here).
void describeTruth(const SimulatorOptions& o, const Geometry& g, const std::vector<int>& contacts,
                   const std::vector<int>& checks, Truth& truth) {
  truth.options = o;
  truth.tool_R_sensor = g.tool_R_sensor;
  truth.tool_t_sensor_mm = g.tool_t_sensor;
  if (o.eye_to_hand) {
    // The calibration's transform is base_T_sensor: the fixed sensor's pose (base_R_tool = I).
    truth.tool_t_sensor_mm = g.sensorOrigin(0);
  }
  truth.gantry_matrix = g.gantry;
  truth.intrinsics = g.intrinsics;
  truth.board = g.board;
  truth.board_top_z_mm = g.scene.top_z;
  truth.circle_diameter_mm = g.board.isCircles() ? circleDiameterMm(o) : 0.0;
  for (std::size_t i = 0; i < g.markers_base.size(); ++i) {
    truth.markers_base_mm.emplace_back(g.board.marker(static_cast<int>(i)), g.markers_base[i]);
  }
  for (const auto& c : g.scene.clutter) {
    TruthClutter t;
    t.shape = c.cylinder ? "cylinder" : "box";
    t.center_mm = c.center;
    t.size_mm = 2.0 * c.half;
    t.height_mm = c.height;
    t.rotation_deg = c.rotation_rad * 180.0 / kPi;
    truth.clutter.push_back(t);
  }

  sim::Rng contact_rng(sim::streamSeed(o.seed, sim::kStreamContactNoise));
  const Eigen::Matrix3d gantry_inverse = g.gantry.inverse();
  if (o.c_axis) truth.c_axis = simulatedCAxis(o);
  if (truth.c_axis) truth.c_axis->sensor_after = o.c_sensor_after;  // as g.turning
  auto touch = [&](int index, int contact_number, std::optional<double> c_deg) {
    TruthTouch t;
    t.marker = g.board.marker(index);
    t.base_true_mm = g.markers_base[static_cast<std::size_t>(index)];
    t.c_deg = c_deg;
    for (int a = 0; a < 3; ++a) t.noise_mm[a] = o.contact_noise_mm * contact_rng.normal();
    for (const auto& off : o.contact_offsets) {
      const bool hit = off.contact_number != 0 ? off.contact_number == contact_number
                                               : g.board.index(off.marker) == index;
      if (hit) t.offset_mm += off.offset_mm;
    }
    // The robot reports its own axes' coordinates of where the TCP physically is at C = 0: with C
    // turned the TCP stands tcpOffsetAt(C) from there.
    const Eigen::Vector3d turned = truth.c_axis ? truth.c_axis->tcpOffsetAt(c_deg.value_or(0.0)) : Eigen::Vector3d::Zero();
    t.base_reported_mm = gantry_inverse * (t.base_true_mm - turned + t.noise_mm) + t.offset_mm;
    return t;
  };
  const std::optional<double> no_c = o.c_axis ? std::optional<double>(0.0) : std::nullopt;
  int number = 0;
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    if (i == 0 && o.c_axis) {
      // The first contact's marker at every C angle: the axis's measurement.
      for (const double c : o.c_angles_deg) truth.contacts.push_back(touch(contacts[i], ++number, c));
    } else {
      truth.contacts.push_back(touch(contacts[i], ++number, no_c));
    }
  }
  // Each check at an angle of its own over the whole turn (its own stream: the checks' noise
  // stays what it is without the C axis).
  sim::Rng c_rng(sim::streamSeed(o.seed, sim::kStreamCAngles));
  for (const int i : checks) {
    const std::optional<double> c =
        o.c_axis ? std::optional<double>(std::round(36000.0 * c_rng.uniform() - 18000.0) / 100.0) : std::nullopt;
    truth.checks.push_back(touch(i, 0, c));
  }
}

/// `image` into `file` (PNG or TIFF, by its extension; filters/image_io.h).
void writeSimulatedImage(const fs::path& file, const cv::Mat& image) {
  try {
    filters::writeImage(file, image);
  } catch (const filters::ImageIoError& e) {
    throw std::runtime_error("cannot write " + file.string() + ": " + e.reason());
  }
}

/// Capture `stem` written in one of the other capture formats (docs/dataset-format.md, "Other
/// capture formats"): an organized binary PLY, or a depth map (16-bit PNG in 0.1 mm, float TIFF in
/// metres) with its image as a PNG. `scale` takes mm to the cloud's unit (PLY only).
void writeOtherFormat(const SimulatorOptions& o, const sim::RenderedCapture& r, const fs::path& folder,
                      const std::string& stem, float scale, CaptureSpec& spec) {
  const int w = r.image.cols, h = r.image.rows;
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  auto write_image = [&] {
    const fs::path image_file = folder / (stem + ".png");
    writeSimulatedImage(image_file, r.image);
    spec.image = image_file;
  };
  if (o.capture_format == CaptureFileFormat::ply) {
    std::vector<float> xyz(3 * n);
    for (std::size_t i = 0; i < n; ++i) {
      for (int c = 0; c < 3; ++c) xyz[3 * i + static_cast<std::size_t>(c)] = r.points[i][c] * scale;
    }
    // The colour in the vertices when it is 8-bit (as the PCD fields hold it), else beside.
    cv::Mat grey8;
    if (r.image.depth() == CV_8U && o.cloud_colour != CloudColour::image) grey8 = r.image;
    std::vector<std::uint8_t> bgr;
    if (!grey8.empty() && o.cloud_colour != CloudColour::intensity) {
      bgr.resize(3 * n);
      for (std::size_t i = 0; i < n; ++i) bgr[3 * i] = bgr[3 * i + 1] = bgr[3 * i + 2] = grey8.data[i];
    }
    const fs::path file = folder / (stem + ".ply");
    filters::writeOrganizedPly(file, static_cast<std::size_t>(w), static_cast<std::size_t>(h), xyz.data(),
                               !grey8.empty() && bgr.empty() ? grey8.data : nullptr, bgr.empty() ? nullptr : bgr.data());
    spec.cloud = file;
    if (grey8.empty()) write_image();
    return;
  }
  const bool png = o.capture_format == CaptureFileFormat::depth_png;
  const bool range = o.depth_kind == filters::DepthKind::range;
  cv::Mat depth(h, w, png ? CV_16UC1 : CV_32FC1);
  for (std::size_t i = 0; i < n; ++i) {
    const float z = r.points[i].z();
    const bool hole = !std::isfinite(z) || z <= 0.0f;
    // z, or the range |p| (the point lies on its pixel's ray: p = |p| ray / |ray|), in double.
    const double value = range && !hole ? r.points[i].cast<double>().norm() : static_cast<double>(z);
    if (png) {
      const double units = std::round(value * 10.0);  // 0.1 mm
      if (!hole && units > 65535.0) {
        bad(std::string(range ? "a range" : "a depth") + " of " + fmtNumber(value) +
            " mm does not fit a 16-bit depth PNG in 0.1 mm (at most 6553.5 mm); use --format depth_tiff");
      }
      depth.ptr<std::uint16_t>()[i] = hole ? 0 : static_cast<std::uint16_t>(units);
    } else {
      depth.ptr<float>()[i] = hole ? 0.0f : static_cast<float>(0.001 * value);  // metres
    }
  }
  const fs::path file = folder / (stem + (png ? ".depth.png" : ".tiff"));
  writeSimulatedImage(file, depth);
  spec.cloud.clear();
  spec.depth = file;
  write_image();
}

/// Renders capture k, writes its cloud (and image), and returns its spec and its truth.
std::pair<CaptureSpec, TruthCapture> writeCapture(const SimulatorOptions& o, const Geometry& g, std::size_t k,
                                                   const fs::path& dir) {
  TruthCapture tc;
  tc.id = g.ids[k];
  tc.robot_reported_mm = g.robot_reported[k];
  tc.robot_true_mm = g.robot_true[k];
  tc.holes = chooseHoles(o, g, k);
  if (g.turning) tc.c_deg = g.c_deg[k];
  const sim::SensorView view{g.intrinsics, g.sensorR(k), g.sensorOrigin(k)};
  const Eigen::Vector2d band_centre = projectToImage(g.intrinsics, g.toSensor(k, g.board_centre));
  const sim::RenderedCapture r =
      sim::renderCapture(g.scene, o.render, view, o.seed, static_cast<int>(k), tc.holes, band_centre);
  for (std::size_t i = 0; i < g.markers_base.size(); ++i) {
    TruthMarkerView m;
    m.marker = g.board.marker(static_cast<int>(i));
    m.sensor_mm = g.markers_sensor[k][i];
    m.uv_px = g.markers_uv[k][i];
    const long u = std::lround(m.uv_px.x());
    const long v = std::lround(m.uv_px.y());
    m.in_image = u >= 0 && v >= 0 && u < o.width_px && v < o.height_px;
    m.in_hole = m.in_image && r.in_hole[static_cast<std::size_t>(v) * o.width_px + static_cast<std::size_t>(u)];
    tc.markers.push_back(m);
  }

  char prefix[24];
  std::snprintf(prefix, sizeof(prefix), "%02zu_", k);
  const fs::path cloud_file = dir / "captures" / (prefix + tc.id + ".pcd");
  CaptureSpec spec;
  spec.id = tc.id;
  spec.cloud = cloud_file;
  spec.robot_mm = tc.robot_reported_mm;
  spec.c_deg = tc.c_deg;
  const float scale = o.cloud_units == filters::CloudUnits::m ? 0.001f : 1.0f;
  if (o.capture_format != CaptureFileFormat::pcd) {
    writeOtherFormat(o, r, dir / "captures", prefix + tc.id, scale, spec);
    return {spec, tc};
  }
  // gantrycal's own PCD writer (no pcl_io in the tool); throws std::runtime_error naming the file.
  switch (o.cloud_colour) {
    case CloudColour::rgb: filters::savePcd(cloud_file, makeCloud<pcl::PointXYZRGB>(r, scale), o.pcd_encoding); break;
    case CloudColour::rgba: filters::savePcd(cloud_file, makeCloud<pcl::PointXYZRGBA>(r, scale), o.pcd_encoding); break;
    case CloudColour::intensity: filters::savePcd(cloud_file, makeCloud<pcl::PointXYZI>(r, scale), o.pcd_encoding); break;
    case CloudColour::image: {
      filters::savePcd(cloud_file, makeCloud<pcl::PointXYZ>(r, scale), o.pcd_encoding);
      const fs::path image_file = dir / "captures" / (prefix + tc.id + ".png");
      writeSimulatedImage(image_file, r.image);
      spec.image = image_file;
      break;
    }
  }
  return {spec, tc};
}

}  // namespace

SimulationResult simulateDataset(const SimulatorOptions& o, const fs::path& out_dir) {
  const auto start = std::chrono::steady_clock::now();
  SimulationResult result;
  Geometry g = buildGeometry(o);
  warnBoardOutline(g, o.view_margin_px.value_or(0.008 * o.width_px), result.warnings);
  warnPlateOutOfView(g, result.warnings);
  placeClutter(o, g, result.warnings);
  const auto [contacts, checks] = resolveTouches(o, g);
  prepareOutput(out_dir, o.overwrite);
  const fs::path dir = fs::absolute(out_dir);

  Truth& truth = result.truth;
  describeTruth(o, g, contacts, checks, truth);
  Dataset& ds = result.dataset;
  ds.file = dir / "dataset.yaml";
  ds.mounting = o.eye_to_hand ? Mounting::eye_to_hand : Mounting::eye_in_hand;
  ds.cloud_units = o.cloud_units;
  if (o.capture_format == CaptureFileFormat::depth_png || o.capture_format == CaptureFileFormat::depth_tiff) {
    // The depth maps' units and the sensor's pinhole model (its radial k1 k2 in OpenCV's order).
    const bool png = o.capture_format == CaptureFileFormat::depth_png;
    ds.depth_units = png ? "0.1" : "m";
    ds.depth_mm_per_unit = png ? 0.1 : 1000.0;
    filters::DepthIntrinsics k;
    k.fx = g.intrinsics.fx_px;
    k.fy = g.intrinsics.fy_px;
    k.cx = g.intrinsics.cx_px;
    k.cy = g.intrinsics.cy_px;
    k.distortion = {g.intrinsics.k1, g.intrinsics.k2, 0.0, 0.0, 0.0};
    ds.intrinsics = k;
    // Only a range map says so: z is the default, and z datasets keep the bytes they had.
    if (o.depth_kind == filters::DepthKind::range) ds.depth_kind = o.depth_kind;
  }
  ds.board = g.board;
  if (o.c_axis) ds.c_axis = CAxisSpec{o.c_sensor_after ? CAxisSensor::after_c : CAxisSensor::before_c, 0, false};
  for (const auto& t : truth.contacts) ds.contacts.push_back({t.marker, t.base_reported_mm, 0, t.c_deg, {}, false, Eigen::Matrix3d::Zero()});
  for (const auto& t : truth.checks) ds.checks.push_back({t.marker, t.base_reported_mm, 0, t.c_deg, {}, false, Eigen::Matrix3d::Zero()});

  for (std::size_t k = 0; k < g.ids.size(); ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    auto [spec, tc] = writeCapture(o, g, k, dir);
    ds.captures.push_back(std::move(spec));
    truth.captures.push_back(std::move(tc));
    spdlog::debug("simulate: capture '{}' in {:.2f} s", g.ids[k],
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }

  result.dataset_file = ds.file;
  result.truth_file = dir / "truth.yaml";
  saveDataset(ds, result.dataset_file);
  saveTruth(truth, result.truth_file);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace gantrycal::pipeline
