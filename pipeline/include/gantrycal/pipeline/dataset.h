#pragma once
// The dataset model: one calibration session of one gantry cell, as `dataset.yaml` describes it
// (format gantrycal-dataset/1, docs/dataset-format.md).
#include <gantrycal/calib/board.h>
#include <gantrycal/filters/cloud_frame_convention.h>
#include <gantrycal/filters/depth_intrinsics.h>
#include <gantrycal/filters/units.h>

#include <gantrycal/calib/robot_axes.h>

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace gantrycal::filters {
struct CaptureLoadOptions;  // capture_loader.h
}

namespace gantrycal::pipeline {

// The board and its markers are the one model of calib/board.h.
using calib::Board;
using calib::MarkerRef;
using calib::Pattern;

/// eye_in_hand: the sensor on the gantry head, result tool_T_sensor; eye_to_hand: the sensor fixed
/// above the work area, the board static on the table, no robot moves, result base_T_sensor
/// (docs/dataset-format.md, "Mounting eye_to_hand").
enum class Mounting { eye_in_hand, eye_to_hand };
const char* toString(Mounting mounting);
/// "tool_T_sensor" or "base_T_sensor".
const char* transformName(Mounting mounting);

/// Where the sensor sits against a rotary C axis about the gantry's Z (docs/dataset-format.md, "A C
/// axis"): before_c on the Z carriage, only the tool turns with C (the TCP circles the axis);
/// after_c on the turning part, the sensor turns with the tool.
enum class CAxisSensor { before_c, after_c };
const char* toString(CAxisSensor sensor);

/// dataset.yaml's `c_axis:` section.
struct CAxisSpec {
  CAxisSensor sensor = CAxisSensor::before_c;
  int line = 0;  ///< of the section in dataset.yaml (1-based)
  /// `sensor: auto`: the mounting is told by the captures (pipeline/c_axis.h,
  /// checkCAxisMounting); `sensor` is then before_c until they have.
  bool automatic = false;
};

struct CaptureSpec {
  std::string id;
  std::filesystem::path cloud;                ///< PCD or PLY, resolved (absolute or relative to the cwd); empty for a depth capture
  std::optional<std::filesystem::path> depth; ///< a depth map instead of `cloud` (docs/dataset-format.md, "Other capture formats")
  std::optional<std::filesystem::path> image; ///< pixel-aligned image, resolved (required with `depth`)
  Eigen::Vector3d robot_mm = Eigen::Vector3d::Zero();  ///< TCP position in base (eye_to_hand: none, zero)
  int line = 0;                               ///< line of the entry in dataset.yaml (1-based)
  /// `c_deg`: the C axis's reading at this stop, deg (only with `c_axis:`; absent is C = 0).
  std::optional<double> c_deg;

  /// The file the capture's geometry is read from: `depth` when given, else `cloud`.
  const std::filesystem::path& source() const { return depth ? *depth : cloud; }
};

/// A marker touched with the TCP, as dataset.yaml lists it: a contact (used to solve t) or a
/// check (only reported). The solver's own record of it is calib::TouchedMarker.
struct TouchEntry {
  MarkerRef marker;
  Eigen::Vector3d base_mm = Eigen::Vector3d::Zero();  ///< TCP position in base while touching (robot_axes applied)
  int line = 0;
  /// `c_deg`: the C axis's reading while touching, deg (required with `c_axis:`, refused without).
  std::optional<double> c_deg;
  /// How messages name it when it is not the dataset's own entry (e.g. one marker's touches at
  /// several C angles combined); empty: "contacts[i]" / "checks[i]".
  std::string label;
  /// Moved to where the TCP stood by the C axis (prepareCAxis): base_mm is no longer as written.
  bool c_corrected = false;
  /// What the C axis's own error adds to base_mm's (mm^2, base; zero unless c_corrected).
  Eigen::Matrix3d c_covariance_mm2 = Eigen::Matrix3d::Zero();
};

struct Dataset {
  std::filesystem::path file;  ///< the dataset.yaml that was read
  std::string units = "mm";
  Mounting mounting = Mounting::eye_in_hand;
  filters::CloudUnits cloud_units = filters::CloudUnits::mm;
  /// sensor.cloud_frame: the convention the PCD / PLY clouds are written in, converted to the
  /// camera frame when loaded (filters/cloud_frame.h).
  filters::CloudFrame cloud_frame = filters::CloudFrame::camera;
  /// sensor.depth_units as written ("m", "mm" or a number) and in mm per stored value; set when
  /// given (required when a capture has `depth`).
  std::string depth_units;
  std::optional<double> depth_mm_per_unit;
  /// sensor.depth_kind when given: what the depth maps' values are, z along the optical axis or
  /// the range along each pixel's ray. Absent means z (depthKind()).
  std::optional<filters::DepthKind> depth_kind;
  /// sensor.intrinsics of the depth maps' pixel grid (required when a capture has `depth`).
  std::optional<filters::DepthIntrinsics> intrinsics;
  Board board;
  Eigen::Matrix3d base_R_tool = Eigen::Matrix3d::Identity();
  bool tool_rotation_given = false;
  /// `robot_axes`: how the controller counts its axes against the right-handed base frame. Every
  /// robot_mm and base_mm here is already in base (converted when read, converted back when
  /// written); outputs fed back to the controller convert with robot_axes.toController.
  calib::RobotAxes robot_axes;
  bool robot_axes_given = false;  ///< dataset.yaml has `robot_axes:` (even the identity)
  std::vector<CaptureSpec> captures;
  std::vector<TouchEntry> contacts;
  std::vector<TouchEntry> checks;
  /// What the parser noticed but could accept (e.g. two captures at one robot position, a check
  /// on a contact's marker); calibrate and validate print them.
  std::vector<std::string> warnings;
  /// `c_axis:`: the gantry head has a rotary C axis and the captures and touches give its angle.
  std::optional<CAxisSpec> c_axis;

  /// sensor.depth_kind, z when not given.
  filters::DepthKind depthKind() const { return depth_kind.value_or(filters::DepthKind::z); }
};

/// A dataset that cannot be read: the message names the file, the line and the key at fault
/// and says what to do.
class DatasetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// How to load `capture` of `dataset` with filters::loadCapture(capture.source(), options):
/// units (sensor.cloud_units), image and, for a depth capture, depth_units, depth_kind and intrinsics.
filters::CaptureLoadOptions captureLoadOptions(const Dataset& dataset, const CaptureSpec& capture);

/// Reads `path` (a dataset.yaml, or a folder holding one), strictly: unknown keys, wrong types,
/// missing required keys, duplicate capture ids, markers outside the grid, fewer than 3 captures
/// (eye_to_hand: none; and no `robot` key), no contact (eye_to_hand: fewer than 3), or contacts (checks) that lie about 1000 times closer together than their markers
/// on the board (written in metres) throw DatasetError. Paths in it are resolved relative to its
/// folder.
Dataset loadDataset(const std::filesystem::path& path);

/// Only the `sensor:` section of `path` (a dataset.yaml, a folder holding one, or a file holding
/// just `sensor:`), read by the same strict reader as loadDataset: cloud_units (automatic when
/// absent), depth_units, depth_kind and intrinsics of the returned Dataset are set, and base_R_tool from a
/// top-level `tool_rotation:` when there is one; nothing else is read or checked. For a depth map
/// taken outside a dataset (`gantrycal locate --depth`). Throws
/// DatasetError naming the file, line and key; also when there is no `sensor:` section.
Dataset loadSensorSection(const std::filesystem::path& path);

/// A capture session's setup (`gantrycal assist --setup FILE`, docs/assist.md): dataset.yaml's keys
/// without captures, contacts and checks (format, board, and as needed units, mounting, sensor,
/// tool_rotation, robot_axes), read by the same strict reader; captures, contacts or checks in it,
/// like any other error, throw DatasetError naming the file, line and key.
Dataset loadSetup(const std::filesystem::path& file);

/// Parses dataset YAML held in memory; `file` names it in messages and anchors relative paths.
Dataset parseDataset(const std::string& yaml_text, const std::filesystem::path& file);

/// Writes `dataset` as `file` in format gantrycal-dataset/1, with capture paths written relative
/// to the file's folder where they lie below it. Written atomically (temporary file + rename).
void saveDataset(const Dataset& dataset, const std::filesystem::path& file);

/// One capture and its board as a command line gives them (`gantrycal inspect CAPTURE.pcd
/// --pattern P --rows R --cols C --spacing MM --cloud-units U`), as text where the user typed it.
struct SingleCaptureOptions {
  std::filesystem::path cloud;                 ///< the organized .pcd
  std::optional<std::filesystem::path> image;  ///< its pixel-aligned image, when not in the PCD
  std::string pattern = "chessboard";          ///< chessboard | circles | asymmetric_circles
  int rows = 0;                                ///< 0: not given
  int cols = 0;
  double spacing_mm = 0.0;                     ///< 0: not given
  std::string cloud_units = "auto";            ///< mm | m | auto
};

/// A dataset of the one capture `options.cloud` (id: the file's stem), for the per-capture stages
/// only: no moves, no contacts. Its board and cloud units are checked as dataset.yaml's are
/// (calib::Board::validate, filters::parseCloudUnits); a bad or missing value throws DatasetError
/// naming the option (--pattern, --rows, --cols, --spacing, --cloud-units) and what it takes.
Dataset singleCaptureDataset(const SingleCaptureOptions& options);

}  // namespace gantrycal::pipeline
