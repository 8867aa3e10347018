#pragma once
// The ground truth of a simulated dataset: `truth.yaml` beside `dataset.yaml`
// (format gantrycal-truth/1, docs/simulator.md). `gantrycal calibrate` never reads it; tests and
// regression runs compare a calibration against it.
//
// Pixel convention: the centre of pixel (u, v) is at the integer coordinates (u, v); u is the
// column (grows rightwards, sensor +x), v the row (grows downwards, sensor +y). The pixel covers
// [u - 0.5, u + 0.5] x [v - 0.5, v + 0.5]. This is OpenCV's convention (cv::projectPoints).
#include <gantrycal/calib/board.h>
#include <gantrycal/pipeline/simulator_options.h>

#include <Eigen/Core>

#include <filesystem>
#include <stdexcept>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace gantrycal::pipeline {

/// Pinhole camera with two radial distortion terms (OpenCV's model without tangential terms):
/// x = X / Z, y = Y / Z, d = 1 + k1 r^2 + k2 r^4 (r^2 = x^2 + y^2), u = fx x d + cx, v = fy y d + cy.
struct SensorIntrinsics {
  int width_px = 0;
  int height_px = 0;
  double fx_px = 0.0;
  double fy_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;
  double k1 = 0.0;
  double k2 = 0.0;
};

/// Projects a point of the sensor frame (mm, Z > 0) to the image (px, pixel centres at integers).
Eigen::Vector2d projectToImage(const SensorIntrinsics& intrinsics, const Eigen::Vector3d& p_sensor_mm);

/// The ray through image point (u, v): the direction (x, y, 1) in the sensor frame, undistorted
/// (Newton iterations on the radial model; exact inverse of projectToImage within 1e-12).
Eigen::Vector3d backProject(const SensorIntrinsics& intrinsics, double u_px, double v_px);

/// One marker as seen in one capture.
struct TruthMarkerView {
  calib::MarkerRef marker;
  Eigen::Vector3d sensor_mm = Eigen::Vector3d::Zero();  ///< true position in the sensor frame
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();      ///< true projection (pixel convention above)
  bool in_image = true;  ///< projection inside the image
  bool in_hole = false;  ///< the pixel nearest to uv_px lies in a NaN hole blob of the cloud
};

/// A NaN blob cut into one capture's cloud.
struct TruthHole {
  Eigen::Vector2d center_px = Eigen::Vector2d::Zero();
  double radius_px = 0.0;
  bool on_marker = false;  ///< placed over a marker on purpose
};

struct TruthCapture {
  std::string id;
  Eigen::Vector3d robot_reported_mm = Eigen::Vector3d::Zero();  ///< as written in dataset.yaml
  Eigen::Vector3d robot_true_mm = Eigen::Vector3d::Zero();  ///< where the TCP really was (base)
  std::vector<TruthMarkerView> markers;  ///< every marker of the board, in index order
  std::vector<TruthHole> holes;
  std::optional<double> c_deg;  ///< the C encoder's reading at this capture (a sensor after C only)
};

/// A marker touched with the TCP (a contact or a check).
struct TruthTouch {
  calib::MarkerRef marker;
  Eigen::Vector3d base_true_mm = Eigen::Vector3d::Zero();      ///< the marker's true position
  Eigen::Vector3d base_reported_mm = Eigen::Vector3d::Zero();  ///< as written in dataset.yaml
  Eigen::Vector3d noise_mm = Eigen::Vector3d::Zero();          ///< contact noise drawn
  Eigen::Vector3d offset_mm = Eigen::Vector3d::Zero();         ///< injected offset (interference)
  std::optional<double> c_deg;  ///< the C encoder's reading while touching (a simulated C axis only)
};

/// A simulated C axis (SimulatorOptions::c_axis), before or after the sensor: the TCP at C = c stands at the
/// controller's position plus (I - Rot(direction, encoder_scale c)) (-tcp_offset_mm)
/// (calib/c_axis/tool_axis.h (1)).
struct TruthCAxis {
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  ///< unit, base
  Eigen::Vector3d tcp_offset_mm = Eigen::Vector3d::Zero();  ///< the TCP from the axis at C = 0, perpendicular to it
  double encoder_scale = 1.0;
  /// Where the TCP stands at C = `c_deg` against where it stands at C = 0, base, mm.
  Eigen::Vector3d tcpOffsetAt(double c_deg) const;
  /// The sensor turns with the tool (SimulatorOptions::c_sensor_after): truth.yaml's `sensor: after_c`.
  bool sensor_after = false;
  /// The turn at C = `c_deg`: Rot(direction, encoder_scale c_deg).
  Eigen::Matrix3d turnAt(double c_deg) const;
};

/// An object standing on the table.
struct TruthClutter {
  std::string shape;  ///< "box" or "cylinder"
  Eigen::Vector2d center_mm = Eigen::Vector2d::Zero();  ///< base x, y of its axis
  Eigen::Vector2d size_mm = Eigen::Vector2d::Zero();    ///< box: x and y extent; cylinder: diameter twice
  double height_mm = 0.0;                                ///< above the table
  double rotation_deg = 0.0;                             ///< about base Z (boxes)
};

struct Truth {
  /// The options the data was made with: simulateDataset() records all of them; loadTruth()
  /// fills what truth.yaml holds (command_line, seed, the board and its print, board thickness
  /// and rotation, table_z_mm and every parameter with a truth key: the noise) and leaves the
  /// rest at their defaults.
  SimulatorOptions options;
  /// The calibration's transform: p_tool = tool_R_sensor * p_sensor + tool_t_sensor_mm; with
  /// options.eye_to_hand (truth.yaml's `mounting: eye_to_hand`) base_T_sensor instead, p_base =
  /// tool_R_sensor * p_sensor + tool_t_sensor_mm (truth.yaml's key `base_T_sensor`).
  Eigen::Matrix3d tool_R_sensor = Eigen::Matrix3d::Identity();
  Eigen::Vector3d tool_t_sensor_mm = Eigen::Vector3d::Zero();
  Eigen::Matrix3d base_R_tool = Eigen::Matrix3d::Identity();
  /// Physical TCP position = gantry_matrix * reported position (+ robot noise); identity when the
  /// gantry's axes are perfect.
  Eigen::Matrix3d gantry_matrix = Eigen::Matrix3d::Identity();
  SensorIntrinsics intrinsics;
  calib::Board board;               ///< as printed and in dataset.yaml (simulatedBoard())
  double board_top_z_mm = 0.0;      ///< base z of the board's printed top surface
  double circle_diameter_mm = 0.0;  ///< circle grids only: as printed (circleDiameterMm())
  std::vector<std::pair<calib::MarkerRef, Eigen::Vector3d>> markers_base_mm;  ///< every marker, index order
  std::vector<TruthCapture> captures;
  std::vector<TruthTouch> contacts;
  std::vector<TruthTouch> checks;
  std::vector<TruthClutter> clutter;
  std::optional<TruthCAxis> c_axis;  ///< truth.yaml's c_axis: the simulated C axis, when there is one
};

/// truth.yaml that cannot be read; the message names the file and the key at fault.
class TruthError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Writes `truth` as `file` (format gantrycal-truth/1).
void saveTruth(const Truth& truth, const std::filesystem::path& file);

/// Reads a truth.yaml (or the folder holding one); throws TruthError.
Truth loadTruth(const std::filesystem::path& path);

}  // namespace gantrycal::pipeline
