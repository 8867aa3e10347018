#pragma once
// calibration.yaml (formats gantrycal-calibration/1 and /2, docs/outputs.md) read back, and written in
// the notations of the systems it goes into: `gantrycal export` and `gantrycal locate`.
#include <gantrycal/calib/c_axis/sensor_after_c.h>
#include <gantrycal/calib/c_axis/tool_axis.h>
#include <gantrycal/calib/conventions.h>
#include <gantrycal/calib/robot_axes.h>

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace gantrycal::pipeline {

/// A calibration.yaml that cannot be used: names the file, the line and the key (exit 2).
class CalibrationFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The optional correction of the sensor's own scale: apply to the sensor's points first,
/// p = matrix * p_sensor (docs/outputs.md, sensor_correction).
struct SensorCorrection {
  Eigen::Matrix3d matrix = Eigen::Matrix3d::Identity();
  std::optional<double> scale;  ///< set when the correction is uniform (matrix = scale * I)
  double sigma = 0.0;
};

/// What calibration.yaml says.
struct CalibrationFile {
  std::filesystem::path file;
  bool eye_to_hand = false;        ///< mounting: eye_to_hand (base_T_sensor) or eye_in_hand (tool_T_sensor)
  std::string transform = "tool_T_sensor";
  calib::RigidTransform target_T_sensor;  ///< tool_T_sensor or base_T_sensor, mm
  std::optional<double> rotation_sigma_deg;          ///< uncertainty.rotation_deg (absent: not estimated)
  std::optional<Eigen::Vector3d> translation_sigma_mm;  ///< uncertainty.translation_mm
  std::optional<SensorCorrection> sensor_correction;
  bool best_effort = false;
  /// robot_axes: how the controller counts its axes against the right-handed frame the transform
  /// is in (identity when absent). locate takes and gives positions in the controller's axes.
  calib::RobotAxes robot_axes;
  /// c_axis (format version 2): the head's C axis (sensor before or after C): direction_base, offset_mm,
  /// encoder_scale, tilt and their sigmas as the touches measured them (status ok), or the TCP on
  /// the axis (status tool_on_axis, offset zero). tcpOffsetAt(c) is where the TCP stands at C = c
  /// against the controller's position.
  std::optional<calib::ToolAxisResult> c_axis;
  /// c_axis.sensor: after_c: the sensor turns with the tool about that axis, tool_T_sensor is its
  /// pose at C = 0 (calib/c_axis/sensor_after_c.h (1)), so where it sees a point depends on the C
  /// angle it saw it at (locatePoint's seen_c_deg).
  bool c_sensor_after = false;
  /// c_axis.joint_covariance (after_c): the transform's and the axis's joint covariance
  /// (calib::TurningSensor::covariance); unset: the 1 sigma of a located point is not estimated.
  std::optional<Eigen::Matrix<double, 11, 11>> c_joint_covariance;

  /// "tool" or "base": the frame the transform maps sensor points into.
  std::string targetFrame() const { return eye_to_hand ? "base" : "tool"; }
};

/// Reads calibration.yaml strictly (unknown keys refused; rotation, matrix and quaternion must be
/// a rotation and agree with each other). Throws CalibrationFileError.
CalibrationFile loadCalibrationFile(const std::filesystem::path& file);
CalibrationFile parseCalibrationYaml(const std::string& text, const std::filesystem::path& file);

enum class ExportFormat { yaml, tf2, easy_handeye2, urdf, opencv, fanuc, kuka, abb, ur };
std::string_view toString(ExportFormat format);
std::optional<ExportFormat> parseExportFormat(std::string_view text);
/// "yaml, tf2, easy_handeye2, urdf, opencv, fanuc, kuka, abb, ur".
std::string exportFormatList();
/// Every format, in that order.
const std::vector<ExportFormat>& allExportFormats();
/// Empty when `name` is a format, otherwise "unknown format 'x'; the formats are ..." (for a
/// command line's check).
std::string checkExportFormat(const std::string& name);
/// The file name `calibrate --export NAME` writes beside calibration.yaml, e.g. "export-tf2.sh".
std::string exportFileName(ExportFormat format);

struct ExportOptions {
  ExportFormat format = ExportFormat::yaml;
  bool inverse = false;  ///< the opposite direction: sensor_T_tool (sensor_T_base)
  /// Frame names; empty: tool / base and sensor, swapped by `inverse` -- for tf2 and easy_handeye2
  /// the sensor is kSensorOpticalFrame (the child must be the frame_id of the sensor's clouds).
  std::string parent;
  std::string child;
  /// easy_handeye2's robot_base_frame of an eye_in_hand calibration (empty: "base"); for
  /// eye_to_hand it is the parent.
  std::string base_frame;
  /// A calibration with a sensor_correction in a notation that cannot carry it (all but yaml
  /// forwards): false refuses (ExportRefused), true writes the rigid part with a comment in the
  /// notation's own syntax saying what is left out and what it costs.
  bool rigid_part = false;
};

/// The sensor's frame name a ROS user's clouds carry by default in tf2 and easy_handeye2: the
/// cloud's own optical frame (x right, y down, z forward, as gantrycal's sensor frame).
inline constexpr const char* kSensorOpticalFrame = "sensor_optical_frame";

/// exportCalibration cannot write the notation asked for without losing what calibration.yaml
/// holds (a sensor_correction in a rigid-only notation, without ExportOptions::rigid_part).
class ExportRefused : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct ExportResult {
  std::string text;  ///< the block to paste, ending in a newline
  /// Said on stderr: what the notation cannot carry (a sensor_correction) and what to do.
  std::vector<std::string> notes;
};

/// The transform of `calibration` in the notation of `options.format` (docs/outputs.md states
/// each convention). Throws std::invalid_argument for a combination that does not exist
/// (easy_handeye2 with inverse), ExportRefused for a sensor_correction the notation cannot carry
/// (unless options.rigid_part).
ExportResult exportCalibration(const CalibrationFile& calibration, const ExportOptions& options);

/// A point seen by the sensor, in base: eye_in_hand: base = M robot + base_R_tool (R C p + t);
/// eye_to_hand: base = R C p + t (C: the sensor correction, identity when absent; M: robot_axes,
/// robot given in the controller's axes).
struct LocatedPoint {
  Eigen::Vector3d base_mm = Eigen::Vector3d::Zero();  ///< right-handed base
  /// The same in the controller's axes (M^T base_mm): what goes back to the controller; equal to
  /// base_mm without robot_axes.
  Eigen::Vector3d controller_mm = Eigen::Vector3d::Zero();
  /// 1 sigma per base axis from the calibration's uncertainty ((E4) of calib/conventions.h);
  /// empty when calibration.yaml has none. The sensor's own noise on p is not included.
  std::optional<Eigen::Vector3d> sigma_mm;
  std::optional<Eigen::Vector3d> controller_sigma_mm;  ///< the same along the controller's axes
  std::optional<Eigen::Matrix3d> covariance_mm2;       ///< the whole covariance, base (with sigma_mm)
};
/// `robot_mm`: the TCP position as the controller gives it (in its axes, robot_axes).
/// The sensor before C (c_axis): where the sensor sees a point does not depend on C. The sensor
/// after C (c_sensor_after): `seen_c_deg`, the C angle the sensor saw the point at, is required
/// (std::invalid_argument naming calibration.yaml without it) and base = M robot +
/// a + Rot(u, s C)(base_R_tool (R C p + t) - a) (sensor_after_c.h (1)); its covariance from
/// c_axis.joint_covariance (calib::TurningSensor::locateCovariance; none without it).
/// `seen_c_deg` with any other calibration is refused the same way.
LocatedPoint locatePoint(const CalibrationFile& calibration, const Eigen::Vector3d& sensor_mm,
                         const Eigen::Vector3d& robot_mm = Eigen::Vector3d::Zero(),
                         const Eigen::Matrix3d& base_R_tool = Eigen::Matrix3d::Identity(),
                         std::optional<double> seen_c_deg = std::nullopt);

/// The controller's position that puts the TCP on `target_base_mm` (right-handed base) with the C
/// axis at `c_deg` (calibration.c_axis's tcpOffsetAt; calib/c_axis/tool_axis.h), in the
/// controller's axes (robot_axes). Throws std::invalid_argument naming calibration.yaml when it
/// has no c_axis.
Eigen::Vector3d robotForTcp(const CalibrationFile& calibration, const Eigen::Vector3d& target_base_mm, double c_deg);
/// A sensor after C (c_sensor_after): the covariance (base) of the controller's position that puts
/// the TCP at C = `reach_c_deg` on the point the sensor saw at `sensor_mm` with C at `seen_c_deg`:
/// the transform's and the axis's errors jointly (calib::TurningSensor::locateCovariance), the
/// sensor correction applied to the point first; nullopt without c_axis.joint_covariance.
std::optional<Eigen::Matrix3d> seenReachCovariance(const CalibrationFile& calibration, const Eigen::Vector3d& sensor_mm,
                                                   const Eigen::Matrix3d& base_R_tool, double seen_c_deg,
                                                   double reach_c_deg);
/// A base covariance's 1 sigma along the controller's axes (robot_axes).
Eigen::Vector3d controllerSigma(const CalibrationFile& calibration, const Eigen::Matrix3d& base_covariance_mm2);
/// Its 1 sigma along the controller's axes: `target_covariance_mm2` (base; e.g. a located point's)
/// plus what the C axis's error adds at `c_deg` (tcpOffsetCovariance of calibration.yaml's
/// c_axis.covariance; zero without it). Throws as robotForTcp.
Eigen::Vector3d robotForTcpSigma(const CalibrationFile& calibration, const Eigen::Matrix3d& target_covariance_mm2,
                                 double c_deg);

}  // namespace gantrycal::pipeline
