// The simulator: options, presets, the scene's geometry and its checks, contacts, and the writing
// of dataset.yaml, the captures and truth.yaml. Rendering: simulator_render.cpp.
#include "simulator_scene.h"

#include <gantrycal/pipeline/simulator.h>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgcodecs.hpp>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <spdlog/spdlog.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace gantrycal::pipeline {
namespace fs = std::filesystem;
using sim::kPi;

// ---------------------------------------------------------------------------------------------
// Names of the enums.

std::string_view toString(PrintPolarity polarity) {
  switch (polarity) {
    case PrintPolarity::dark_on_light: return "dark_on_light";
    case PrintPolarity::light_on_dark: return "light_on_dark";
  }
  return "?";
}

std::optional<PrintPolarity> parsePrintPolarity(std::string_view text) {
  if (text == "dark_on_light" || text == "dark-on-light") return PrintPolarity::dark_on_light;
  if (text == "light_on_dark" || text == "light-on-dark") return PrintPolarity::light_on_dark;
  return std::nullopt;
}

std::string_view toString(PcdEncoding encoding) {
  switch (encoding) {
    case PcdEncoding::ascii: return "ascii";
    case PcdEncoding::binary: return "binary";
    case PcdEncoding::binary_compressed: return "binary_compressed";
  }
  return "?";
}

std::optional<PcdEncoding> parsePcdEncoding(std::string_view text) {
  if (text == "ascii") return PcdEncoding::ascii;
  if (text == "binary") return PcdEncoding::binary;
  if (text == "binary_compressed") return PcdEncoding::binary_compressed;
  return std::nullopt;
}

std::string_view toString(CloudColour colour) {
  switch (colour) {
    case CloudColour::rgb: return "rgb";
    case CloudColour::rgba: return "rgba";
    case CloudColour::intensity: return "intensity";
    case CloudColour::image: return "image";
  }
  return "?";
}

std::optional<CloudColour> parseCloudColour(std::string_view text) {
  if (text == "rgb") return CloudColour::rgb;
  if (text == "rgba") return CloudColour::rgba;
  if (text == "intensity") return CloudColour::intensity;
  if (text == "image") return CloudColour::image;
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// Presets.

std::vector<std::string> simulatorPresetNames() { return {"good", "paper", "demo", "ideal"}; }

SimulatorOptions simulatorPreset(std::string_view name) {
  SimulatorOptions o;  // "good": the in-class defaults
  if (name == "good") return o;
  if (name == "paper" || name == "demo") {
    o.depth_noise_mm = 0.10;
    o.dark_depth_noise_factor = 2.5;
    o.dropout_fraction = 0.005;
    o.dark_dropout_fraction = 0.01;
    o.holes_per_capture = 2;
    o.hole_radius_px = 10.0;
    o.flying_pixel_fraction = 0.6;
    o.clutter_count = 0;  // the paper's table is clear; "good" (and --clutter) put objects on it
    o.image_noise_dn = 2.0;
    o.blur_sigma_px = 1.0;
    o.vignetting = 0.3;
    o.robot_noise_mm = 0.02;
    o.contact_noise_mm = 0.05;
    if (name == "demo") {
      o.width_px = 640;
      o.height_px = 512;
      o.hole_radius_px = 6.0;
      o.blur_sigma_px = 0.7;
      o.seed = 20240611;
    }
    return o;
  }
  if (name == "ideal") {
    o.depth_noise_mm = 0.0;
    o.dark_depth_noise_factor = 1.0;
    o.dropout_fraction = 0.0;
    o.flying_pixel_fraction = 0.0;
    o.clutter_count = 0;
    o.image_noise_dn = 0.0;
    o.blur_sigma_px = 0.0;
    o.vignetting = 0.0;
    o.robot_noise_mm = 0.0;
    o.contact_noise_mm = 0.0;
    return o;
  }
  std::string names;
  for (const auto& n : simulatorPresetNames()) names += (names.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown simulator preset '" + std::string(name) + "'; use one of: " + names);
}

namespace {

[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument(what); }

std::string fmtNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string fmtVector(const Eigen::Vector3d& v) {
  return "[" + fmtNumber(v.x()) + ", " + fmtNumber(v.y()) + ", " + fmtNumber(v.z()) + "]";
}

Eigen::Matrix3d rotX(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); }
Eigen::Matrix3d rotY(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d rotZ(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }
double deg(double d) { return d * kPi / 180.0; }

const std::map<std::string, int>& dictionaryNames() {
  static const std::map<std::string, int> names{
      {"DICT_4X4_50", cv::aruco::DICT_4X4_50},       {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
      {"DICT_4X4_250", cv::aruco::DICT_4X4_250},     {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
      {"DICT_5X5_50", cv::aruco::DICT_5X5_50},       {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
      {"DICT_5X5_250", cv::aruco::DICT_5X5_250},     {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
      {"DICT_6X6_50", cv::aruco::DICT_6X6_50},       {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
      {"DICT_6X6_250", cv::aruco::DICT_6X6_250},     {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
      {"DICT_7X7_50", cv::aruco::DICT_7X7_50},       {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
      {"DICT_7X7_250", cv::aruco::DICT_7X7_250},     {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
      {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
      {"DICT_APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5},
      {"DICT_APRILTAG_25h9", cv::aruco::DICT_APRILTAG_25h9},
      {"DICT_APRILTAG_36h10", cv::aruco::DICT_APRILTAG_36h10},
      {"DICT_APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11}};
  return names;
}

/// The dataset's board for these options.
Board boardOf(const SimulatorOptions& o) {
  Board b;
  b.pattern = o.pattern;
  if (o.pattern == Pattern::charuco) {
    b.squares_x = o.squares_x;
    b.squares_y = o.squares_y;
    b.square_mm = o.square_mm;
    b.marker_mm = o.marker_mm;
    b.dictionary = o.dictionary;
    b.rows = o.squares_y - 1;
    b.cols = o.squares_x - 1;
    b.spacing_mm = o.square_mm;
  } else {
    b.rows = o.rows;
    b.cols = o.cols;
    b.spacing_mm = o.spacing_mm;
  }
  return b;
}

double circleDiameter(const SimulatorOptions& o) {
  if (o.circle_diameter_mm > 0.0) return o.circle_diameter_mm;
  return o.pattern == Pattern::asymmetric_circles ? 0.35 * o.spacing_mm : 0.5 * o.spacing_mm;
}

void checkMarker(const Board& board, const MarkerRef& m, const std::string& what) {
  if (board.pattern == Pattern::charuco) {
    if (!m.isId() || m.id >= board.markerCount()) {
      bad(what + " " + m.toString() + ": a ChArUco board of " + std::to_string(board.squares_x) + " x " +
          std::to_string(board.squares_y) + " squares has corner ids 0 to " + std::to_string(board.markerCount() - 1));
    }
  } else {
    if (m.isId() || m.row < 0 || m.row >= board.rows || m.col < 0 || m.col >= board.cols) {
      bad(what + " " + m.toString() + " is outside the " + std::to_string(board.rows) + " x " +
          std::to_string(board.cols) + " grid; give [row, col] with row 0 to " + std::to_string(board.rows - 1) +
          " and col 0 to " + std::to_string(board.cols - 1));
    }
  }
}

/// The option values on their own (the scene's geometry is checked by buildGeometry()).
void checkValues(const SimulatorOptions& o) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) bad(what);
  };
  require(o.width_px >= 32 && o.width_px <= 8192 && o.height_px >= 32 && o.height_px <= 8192,
          "image size " + std::to_string(o.width_px) + " x " + std::to_string(o.height_px) +
              " px: width and height must be 32 to 8192 (--width, --height)");
  for (const auto& [name, value] : {std::pair{"fx", o.fx_px}, std::pair{"fy", o.fy_px}}) {
    require(!value || (*value > 0.0 && std::isfinite(*value)),
            std::string("focal length ") + name + " must be a positive number of pixels (--" + name + ")");
  }
  require(!o.cx_px || (*o.cx_px >= 0 && *o.cx_px <= o.width_px - 1),
          "principal point cx must lie inside the image, 0 to width - 1 (--cx)");
  require(!o.cy_px || (*o.cy_px >= 0 && *o.cy_px <= o.height_px - 1),
          "principal point cy must lie inside the image, 0 to height - 1 (--cy)");
  require(std::abs(o.k1) < 2.0 && std::abs(o.k2) < 2.0, "radial distortion |k1|, |k2| must be below 2 (--k1, --k2)");
  require(o.sensor_tilt_deg.cwiseAbs().maxCoeff() <= 20.0,
          "sensor tilt " + fmtVector(o.sensor_tilt_deg) +
              " deg: each angle must be within +-20 deg of looking straight down (--tilt)");
  require(o.tool_t_sensor_mm.allFinite() && o.tool_t_sensor_mm.norm() < 1000.0,
          "tool_t_sensor " + fmtVector(o.tool_t_sensor_mm) + " mm: must be finite and within 1 m (--sensor-offset)");

  if (o.pattern == Pattern::charuco) {
    require(o.squares_x >= 3 && o.squares_y >= 3 && o.squares_x <= 100 && o.squares_y <= 100,
            "a ChArUco board needs 3 to 100 squares each way (--squares-x, --squares-y)");
    require(o.square_mm > 0.0, "ChArUco square size must be positive (--square)");
    require(o.marker_mm > 0.0 && o.marker_mm < o.square_mm,
            "ChArUco marker size must be positive and smaller than the square (--marker < --square)");
    const auto& names = dictionaryNames();
    const auto it = names.find(o.dictionary);
    if (it == names.end()) {
      std::string list;
      for (const auto& kv : names) list += (list.empty() ? "" : ", ") + kv.first;
      bad("unknown ArUco dictionary '" + o.dictionary + "' (--dictionary); use one of: " + list);
    }
    const auto dict = cv::aruco::getPredefinedDictionary(it->second);
    const int needed = o.squares_x * o.squares_y / 2;
    require(dict->bytesList.rows >= needed, "dictionary " + o.dictionary + " has " +
                                                std::to_string(dict->bytesList.rows) + " markers; a board of " +
                                                std::to_string(o.squares_x) + " x " + std::to_string(o.squares_y) +
                                                " squares needs " + std::to_string(needed) +
                                                ": choose a larger dictionary or fewer squares");
    require(o.charuco_texels_per_mm >= 2.0 && o.charuco_texels_per_mm <= 50.0,
            "ChArUco texture resolution must be 2 to 50 texels per mm");
  } else {
    require(o.rows >= 2 && o.cols >= 2 && o.rows <= 200 && o.cols <= 200,
            "board of " + std::to_string(o.rows) + " x " + std::to_string(o.cols) +
                " markers: rows and cols must be 2 to 200 (--rows, --cols)");
    require(o.spacing_mm > 0.0 && std::isfinite(o.spacing_mm), "marker spacing must be positive (--spacing)");
    if (o.pattern == Pattern::circles || o.pattern == Pattern::asymmetric_circles) {
      const double limit = o.pattern == Pattern::circles ? 0.9 * o.spacing_mm : 0.9 * o.spacing_mm / std::sqrt(2.0);
      require(o.circle_diameter_mm >= 0.0 && circleDiameter(o) < limit,
              "circle diameter " + fmtNumber(circleDiameter(o)) + " mm: circles would touch their neighbours; "
              "use below " + fmtNumber(limit) + " mm (--circle-diameter)");
    }
  }
  require(o.dark_reflectance >= 0.0 && o.dark_reflectance < o.light_reflectance && o.light_reflectance <= 1.0,
          "reflectances must satisfy 0 <= dark < light <= 1 (--dark-reflectance, --light-reflectance)");
  require(o.table_reflectance >= 0.0 && o.table_reflectance <= 1.0, "table reflectance must be 0 to 1");
  require(o.board_thickness_mm > 0.0 && o.board_thickness_mm <= 100.0,
          "board thickness must be above 0 and at most 100 mm (--board-thickness)");
  require(o.board_margin_mm >= 0.0, "board margin must be >= 0 mm (--board-margin)");
  require(std::abs(o.board_rotation_deg) <= 30.0,
          "board rotation " + fmtNumber(o.board_rotation_deg) +
              " deg: must be within +-30 deg so that the grid's rows run along image +u (--board-rotation)");
  require(o.clutter_count >= 0 && o.clutter_count <= 20, "clutter count must be 0 to 20 (--clutter)");
  require(o.supersample >= 1 && o.supersample <= 8, "supersampling must be 1 to 8 rays per axis (--supersample)");
  require(o.blur_sigma_px >= 0.0 && o.blur_sigma_px <= 20.0, "blur sigma must be 0 to 20 px (--blur)");
  require(o.vignetting >= 0.0 && o.vignetting <= 0.9, "vignetting must be 0 to 0.9 (--vignetting)");
  require(o.image_noise_dn >= 0.0, "image noise must be >= 0 grey levels (--image-noise)");
  require(o.brightness_dn > 0.0 && o.brightness_dn <= 255.0,
          "brightness must be above 0 and at most 255 (--brightness)");
  require(o.image_bits == 8 || o.image_bits == 16, "image bits must be 8 or 16 (--image-bits)");
  require(o.depth_noise_mm >= 0.0 && o.depth_noise_mm <= 50.0, "depth noise must be 0 to 50 mm (--depth-noise)");
  require(o.dark_depth_noise_factor >= 0.0, "dark depth noise factor must be >= 0 (--dark-depth-noise-factor)");
  require(o.dropout_fraction >= 0.0 && o.dropout_fraction <= 1.0, "dropout fraction must be 0 to 1 (--dropouts)");
  require(o.dark_dropout_fraction >= 0.0 && o.dark_dropout_fraction <= 1.0,
          "dark dropout fraction must be 0 to 1 (--dark-dropouts)");
  require(o.holes_per_capture >= 0 && o.holes_per_capture <= 1000, "holes per capture must be 0 to 1000 (--holes)");
  require(o.holes_on_markers_per_capture >= 0, "holes on markers must be >= 0 (--holes-on-markers)");
  require(o.hole_radius_px > 0.0, "hole radius must be positive (--hole-radius)");
  require(o.flying_pixel_fraction >= 0.0 && o.flying_pixel_fraction <= 1.0,
          "flying pixel fraction must be 0 to 1 (--flying-pixels)");
  require(o.flying_pixel_min_step_mm > 0.0, "flying pixel depth step must be positive (--flying-step)");
  require(o.robot_origin_mm.allFinite(), "robot origin must be finite (--robot-origin)");
  require(o.moves_mm.size() >= 2,
          "a dataset needs >= 3 captures: give >= 2 moves (--move X,Y,Z, e.g. --move 60,0,0 --move 0,60,0)");
  for (std::size_t i = 0; i < o.moves_mm.size(); ++i) {
    require(o.moves_mm[i].allFinite() && o.moves_mm[i].norm() > 1e-6,
            "move " + std::to_string(i + 1) + " " + fmtVector(o.moves_mm[i]) +
                " is not a translation: give a non-zero move");
    for (std::size_t j = 0; j < i; ++j) {
      require((o.moves_mm[i] - o.moves_mm[j]).norm() > 1e-6,
              "moves " + std::to_string(j + 1) + " and " + std::to_string(i + 1) + " are the same " +
                  fmtVector(o.moves_mm[i]) + ": give each capture its own position");
    }
  }
  require(o.robot_noise_mm >= 0.0, "robot noise must be >= 0 mm (--robot-noise)");
  require(o.contact_noise_mm >= 0.0, "contact noise must be >= 0 mm (--contact-noise)");
  require(o.gantry_scale_error_ppm.cwiseAbs().maxCoeff() <= 1e4,
          "gantry scale errors must be within +-10000 ppm (--gantry-scale-ppm)");
  require(o.gantry_nonorthogonality_deg.cwiseAbs().maxCoeff() <= 5.0,
          "gantry non-orthogonality must be within +-5 deg per axis pair (--gantry-nonortho-deg)");
  require(o.cloud_units == CloudUnits::mm || o.cloud_units == CloudUnits::m,
          "cloud units must be mm or m (--cloud-units)");
  require(!o.view_margin_px || *o.view_margin_px >= 0.0, "view margin must be >= 0 px (--view-margin)");

  const Board board = boardOf(o);
  const int n_markers = board.markerCount();
  std::set<int> touched;
  for (const auto& m : o.contact_markers) {
    checkMarker(board, m, "contact marker");
    if (!touched.insert(m.index(board)).second) bad("contact marker " + m.toString() + " is listed twice");
  }
  for (const auto& m : o.check_markers) {
    checkMarker(board, m, "check marker");
    if (!touched.insert(m.index(board)).second) {
      bad("marker " + m.toString() + " is listed twice among contacts and checks; a check is never a contact");
    }
  }
  const int n_contacts = o.contact_markers.empty() ? o.contact_count : static_cast<int>(o.contact_markers.size());
  const int n_checks = o.check_markers.empty() ? o.check_count : static_cast<int>(o.check_markers.size());
  require(n_contacts >= 1, "a dataset needs >= 1 contact (--contacts N or --contact MARKER)");
  require(o.contact_count >= 0 && o.check_count >= 0, "contact and check counts must be >= 0");
  require(n_contacts + n_checks <= n_markers,
          std::to_string(n_contacts) + " contacts and " + std::to_string(n_checks) + " checks: the board has only " +
              std::to_string(n_markers) + " markers; touch fewer (--contacts, --checks)");
  for (const auto& off : o.contact_offsets) {
    require(off.offset_mm.allFinite(), "contact offset must be finite");
    if (off.contact_number != 0) {
      require(off.contact_number >= 1 && off.contact_number <= n_contacts,
              "contact offset #" + std::to_string(off.contact_number) + ": there are contacts #1 to #" +
                  std::to_string(n_contacts));
    } else {
      checkMarker(board, off.marker, "contact offset on marker");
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

  Eigen::Vector3d sensorOrigin(std::size_t k) const { return robot_true[k] + tool_t_sensor; }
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
  p.pattern = o.pattern;
  p.inverted = o.print == PrintPolarity::light_on_dark;
  p.dark = o.dark_reflectance;
  p.light = o.light_reflectance;
  if (o.pattern == Pattern::charuco) {
    p.rows = o.squares_y - 1;
    p.cols = o.squares_x - 1;
    p.spacing = o.square_mm;
    const auto dict = cv::aruco::getPredefinedDictionary(dictionaryNames().at(o.dictionary));
    const auto board = cv::aruco::CharucoBoard::create(o.squares_x, o.squares_y, static_cast<float>(o.square_mm),
                                                       static_cast<float>(o.marker_mm), dict);
    // OpenCV 4.6 lays ChArUco object points with y growing down the drawn image (a marker's
    // corner 0, its top-left in the image, has the smallest y); the texture relies on it.
    const auto& first = board->objPoints.at(0);
    if (!(first[0].y < first[3].y)) {
      throw std::logic_error("this OpenCV lays ChArUco object points with y up; the simulator expects y down");
    }
    const int px_per_square = std::max(8, static_cast<int>(std::lround(o.square_mm * o.charuco_texels_per_mm)));
    board->draw(cv::Size(o.squares_x * px_per_square, o.squares_y * px_per_square), p.charuco_texture, 0, 1);
    p.texels_per_mm = px_per_square / o.square_mm;
    for (const auto& c : board->chessboardCorners) p.charuco_corners.emplace_back(c.x, c.y);
  } else {
    p.rows = o.rows;
    p.cols = o.cols;
    p.spacing = o.spacing_mm;
    p.circle_radius = 0.5 * circleDiameter(o);
  }
  return p;
}

/// Builds the geometry and checks it: the sensor looks down from above the board, every marker
/// projects inside every image, the grid runs along +u / +v in the first image.
Geometry buildGeometry(const SimulatorOptions& o) {
  checkValues(o);
  Geometry g;
  g.intrinsics = intrinsicsOf(o);
  checkDistortion(g.intrinsics);
  g.board = boardOf(o);
  // Looking straight down: sensor x = base +X (image +u), y = base -Y (image +v), z = base -Z.
  const Eigen::Matrix3d straight_down = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  g.tool_R_sensor = straight_down * rotX(deg(o.sensor_tilt_deg.x())) * rotY(deg(o.sensor_tilt_deg.y())) *
                    rotZ(deg(o.sensor_tilt_deg.z()));
  g.tool_t_sensor = o.tool_t_sensor_mm;
  g.gantry = gantryMatrix(o);

  // Captures: ids, reported and true TCP positions.
  std::set<std::string> used{"origin"};
  g.ids.push_back("origin");
  g.robot_reported.push_back(o.robot_origin_mm);
  for (std::size_t i = 0; i < o.moves_mm.size(); ++i) {
    std::string id = captureName(o.moves_mm[i]);
    if (id.empty() || used.count(id)) id = "m" + std::to_string(i + 1);
    used.insert(id);
    g.ids.push_back(id);
    g.robot_reported.push_back(o.robot_origin_mm + o.moves_mm[i]);
  }
  sim::Rng robot_rng(sim::streamSeed(o.seed, sim::kStreamRobot));
  std::vector<Eigen::Vector3d> robot_nominal;
  for (const auto& q : g.robot_reported) {
    robot_nominal.push_back(g.gantry * q);
    Eigen::Vector3d noise;
    for (int a = 0; a < 3; ++a) noise[a] = o.robot_noise_mm * robot_rng.normal();
    g.robot_true.push_back(robot_nominal.back() + noise);
  }

  // The scene: table, board centred below the mean of the optical axes (nominal poses).
  sim::Scene& s = g.scene;
  s.table_z = o.table_z_mm;
  s.top_z = o.table_z_mm + o.board_thickness_mm;
  s.table_reflectance = o.table_reflectance;
  s.print = printOf(o);
  const Eigen::Vector3d axis = g.tool_R_sensor.col(2);
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const auto& r : robot_nominal) {
    const Eigen::Vector3d origin = r + g.tool_t_sensor;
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
  s.board_origin = Eigen::Vector3d(centre.x(), centre.y(), s.top_z) - box_centre.x() * s.ex - box_centre.y() * s.ey;

  // Markers in base, in each sensor frame, in each image.
  const int n_markers = s.print.markerCount();
  for (int i = 0; i < n_markers; ++i) g.markers_base.push_back(s.boardToBase(s.print.markerXY(i)));
  const double margin = o.view_margin_px.value_or(0.008 * o.width_px);
  const Eigen::Matrix3d sensor_R_tool = g.tool_R_sensor.transpose();
  for (std::size_t k = 0; k < g.robot_true.size(); ++k) {
    std::vector<Eigen::Vector3d> in_sensor;
    std::vector<Eigen::Vector2d> in_image;
    std::vector<std::string> outside;
    for (int i = 0; i < n_markers; ++i) {
      // p_base = r_k + R p_sensor + t  =>  p_sensor = R^T (p_base - r_k - t).
      const Eigen::Vector3d p = sensor_R_tool * (g.markers_base[static_cast<std::size_t>(i)] - g.sensorOrigin(k));
      const Eigen::Vector2d uv = projectToImage(g.intrinsics, p);
      in_sensor.push_back(p);
      in_image.push_back(uv);
      const bool inside = p.z() > 0.0 && uv.x() >= margin && uv.y() >= margin &&
                          uv.x() <= o.width_px - 1 - margin && uv.y() <= o.height_px - 1 - margin;
      if (!inside) outside.push_back(MarkerRef::fromIndex(g.board, i).toString());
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

  // The spec's marker order: in the first image, columns grow along +u and rows along +v.
  const auto& uv0 = g.markers_uv.front();
  const int rows = s.print.rows;
  const int cols = s.print.cols;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const Eigen::Vector2d here = uv0[static_cast<std::size_t>(r * cols + c)];
      if (c + 1 < cols) {
        const Eigen::Vector2d step = uv0[static_cast<std::size_t>(r * cols + c + 1)] - here;
        if (!(step.x() > std::abs(step.y()))) throw std::logic_error("simulator: grid columns do not run along +u");
      }
      if (r + 1 < rows) {
        const Eigen::Vector2d step = uv0[static_cast<std::size_t>((r + 1) * cols + c)] - here;
        if (!(step.y() > 0.0 && (o.pattern == Pattern::asymmetric_circles || step.y() > std::abs(step.x())))) {
          throw std::logic_error("simulator: grid rows do not run along +v");
        }
      }
    }
  }
  return g;
}

/// Warnings for captures in which the board's outline leaves the image (its markers are all in
/// view, but detectors that need the plain rim around the pattern may fail).
void warnBoardOutline(const Geometry& g, double margin, std::vector<std::string>& warnings) {
  const auto& box = g.scene.board_box;
  const Eigen::Matrix3d sensor_R_tool = g.tool_R_sensor.transpose();
  for (std::size_t k = 0; k < g.robot_true.size(); ++k) {
    for (const auto& [x, y] : {std::pair{box[0], box[1]}, std::pair{box[2], box[1]}, std::pair{box[0], box[3]},
                               std::pair{box[2], box[3]}}) {
      const Eigen::Vector3d p = sensor_R_tool * (g.scene.boardToBase({x, y}) - g.sensorOrigin(k));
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
      const Eigen::Vector3d ray = g.tool_R_sensor * backProject(in, u, v);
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
      const Eigen::Vector3d ray = g.tool_R_sensor * (p / p.z());
      const sim::Hit hit = scene.intersect(g.sensorOrigin(k), ray);
      if (hit.surface != sim::Surface::board_top || std::abs(hit.t - p.z()) > 1e-6) return false;
    }
  }
  return true;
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
  const int rows = g.scene.print.rows;
  const int cols = g.scene.print.cols;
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
    for (const auto& m : o.contact_markers) contacts.push_back(m.index(g.board));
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
      const int i = m.index(g.board);
      if (std::find(contacts.begin(), contacts.end(), i) != contacts.end()) {
        bad("marker " + m.toString() + " is both a contact and a check; a check is never a contact");
      }
      checks.push_back(i);
    }
  }
  for (const auto& off : o.contact_offsets) {
    if (off.contact_number == 0 && std::find(contacts.begin(), contacts.end(), off.marker.index(g.board)) ==
                                       contacts.end() &&
        std::find(checks.begin(), checks.end(), off.marker.index(g.board)) == checks.end()) {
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
void savePcd(const fs::path& file, const pcl::PointCloud<PointT>& cloud, PcdEncoding encoding) {
  int status = 0;
  switch (encoding) {
    case PcdEncoding::ascii: status = pcl::io::savePCDFileASCII(file.string(), cloud); break;
    case PcdEncoding::binary: status = pcl::io::savePCDFileBinary(file.string(), cloud); break;
    case PcdEncoding::binary_compressed: status = pcl::io::savePCDFileBinaryCompressed(file.string(), cloud); break;
  }
  if (status < 0) throw std::runtime_error("cannot write " + file.string());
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

SimulationResult simulateDataset(const SimulatorOptions& o, const fs::path& out_dir) {
  const auto start = std::chrono::steady_clock::now();
  SimulationResult result;
  Geometry g = buildGeometry(o);
  warnBoardOutline(g, o.view_margin_px.value_or(0.008 * o.width_px), result.warnings);
  placeClutter(o, g, result.warnings);
  const auto [contacts, checks] = resolveTouches(o, g);
  prepareOutput(out_dir, o.overwrite);
  const fs::path dir = fs::absolute(out_dir);

  Truth& truth = result.truth;
  truth.command = o.command_line;
  truth.seed = o.seed;
  truth.tool_R_sensor = g.tool_R_sensor;
  truth.tool_t_sensor_mm = g.tool_t_sensor;
  truth.gantry_matrix = g.gantry;
  truth.intrinsics = g.intrinsics;
  truth.board = g.board;
  truth.print = std::string(toString(o.print));
  truth.table_z_mm = g.scene.table_z;
  truth.board_top_z_mm = g.scene.top_z;
  truth.board_thickness_mm = o.board_thickness_mm;
  truth.board_rotation_deg = o.board_rotation_deg;
  truth.circle_diameter_mm =
      (o.pattern == Pattern::circles || o.pattern == Pattern::asymmetric_circles) ? circleDiameter(o) : 0.0;
  for (std::size_t i = 0; i < g.markers_base.size(); ++i) {
    truth.markers_base_mm.emplace_back(MarkerRef::fromIndex(g.board, static_cast<int>(i)), g.markers_base[i]);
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
  TruthNoise& n = truth.noise;
  n.depth_noise_mm = o.depth_noise_mm;
  n.dark_depth_noise_factor = o.dark_depth_noise_factor;
  n.dropout_fraction = o.dropout_fraction;
  n.dark_dropout_fraction = o.dark_dropout_fraction;
  n.holes_per_capture = o.holes_per_capture;
  n.holes_on_markers_per_capture = o.holes_on_markers_per_capture;
  n.hole_radius_px = o.hole_radius_px;
  n.flying_pixel_fraction = o.flying_pixel_fraction;
  n.image_noise_dn = o.image_noise_dn;
  n.blur_sigma_px = o.blur_sigma_px;
  n.vignetting = o.vignetting;
  n.supersample = o.supersample;
  n.robot_noise_mm = o.robot_noise_mm;
  n.contact_noise_mm = o.contact_noise_mm;
  n.gantry_scale_error_ppm = o.gantry_scale_error_ppm;
  n.gantry_nonorthogonality_deg = o.gantry_nonorthogonality_deg;

  sim::Rng contact_rng(sim::streamSeed(o.seed, sim::kStreamContactNoise));
  const Eigen::Matrix3d gantry_inverse = g.gantry.inverse();
  auto touch = [&](int index, int contact_number) {
    TruthTouch t;
    t.marker = MarkerRef::fromIndex(g.board, index);
    t.base_true_mm = g.markers_base[static_cast<std::size_t>(index)];
    for (int a = 0; a < 3; ++a) t.noise_mm[a] = o.contact_noise_mm * contact_rng.normal();
    for (const auto& off : o.contact_offsets) {
      const bool hit = off.contact_number != 0 ? off.contact_number == contact_number
                                               : off.marker.index(g.board) == index;
      if (hit) t.offset_mm += off.offset_mm;
    }
    // The robot reports its own axes' coordinates of where the TCP physically is.
    t.base_reported_mm = gantry_inverse * (t.base_true_mm + t.noise_mm) + t.offset_mm;
    return t;
  };
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    truth.contacts.push_back(touch(contacts[i], static_cast<int>(i) + 1));
  }
  for (const int i : checks) truth.checks.push_back(touch(i, 0));

  // Dataset.
  Dataset& ds = result.dataset;
  ds.file = dir / "dataset.yaml";
  ds.cloud_units = o.cloud_units;
  ds.board = g.board;
  for (const auto& t : truth.contacts) ds.contacts.push_back({t.marker, t.base_reported_mm, 0});
  for (const auto& t : truth.checks) ds.checks.push_back({t.marker, t.base_reported_mm, 0});

  // Render and write each capture.
  sim::RenderSettings rs;
  rs.intrinsics = g.intrinsics;
  rs.supersample = o.supersample;
  rs.blur_sigma_px = o.blur_sigma_px;
  rs.vignetting = o.vignetting;
  rs.image_noise_dn = o.image_noise_dn;
  rs.brightness_dn = o.brightness_dn;
  rs.image_bits = o.image_bits;
  rs.depth_noise_mm = o.depth_noise_mm;
  rs.dark_depth_noise_factor = o.dark_depth_noise_factor;
  rs.dropout_fraction = o.dropout_fraction;
  rs.dark_dropout_fraction = o.dark_dropout_fraction;
  rs.flying_pixel_fraction = o.flying_pixel_fraction;
  rs.flying_pixel_min_step_mm = o.flying_pixel_min_step_mm;
  rs.seed = o.seed;
  const float scale = o.cloud_units == CloudUnits::m ? 0.001f : 1.0f;
  for (std::size_t k = 0; k < g.ids.size(); ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    TruthCapture tc;
    tc.id = g.ids[k];
    tc.robot_reported_mm = g.robot_reported[k];
    tc.robot_true_mm = g.robot_true[k];
    tc.holes = chooseHoles(o, g, k);
    const sim::RenderedCapture r =
        sim::renderCapture(g.scene, rs, g.tool_R_sensor, g.sensorOrigin(k), static_cast<int>(k), tc.holes);
    for (std::size_t i = 0; i < g.markers_base.size(); ++i) {
      TruthMarkerView m;
      m.marker = MarkerRef::fromIndex(g.board, static_cast<int>(i));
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
    switch (o.cloud_colour) {
      case CloudColour::rgb: savePcd(cloud_file, makeCloud<pcl::PointXYZRGB>(r, scale), o.pcd_encoding); break;
      case CloudColour::rgba: savePcd(cloud_file, makeCloud<pcl::PointXYZRGBA>(r, scale), o.pcd_encoding); break;
      case CloudColour::intensity: savePcd(cloud_file, makeCloud<pcl::PointXYZI>(r, scale), o.pcd_encoding); break;
      case CloudColour::image: {
        savePcd(cloud_file, makeCloud<pcl::PointXYZ>(r, scale), o.pcd_encoding);
        const fs::path image_file = dir / "captures" / (prefix + tc.id + ".png");
        if (!cv::imwrite(image_file.string(), r.image)) throw std::runtime_error("cannot write " + image_file.string());
        spec.image = image_file;
        break;
      }
    }
    ds.captures.push_back(spec);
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
