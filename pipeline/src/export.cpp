// calibration.yaml read back, and written for ROS 2, URDF, OpenCV and robot controllers
// (docs/outputs.md, "gantrycal export").
#include <gantrycal/pipeline/export.h>
#include <gantrycal/calib/angles.h>

#include <gantrycal/pipeline/file_io.h>

#include "yaml_reader.h"

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cctype>
#include <iterator>
#include <cmath>
#include <sstream>

namespace gantrycal::pipeline {
namespace fs = std::filesystem;

namespace {

using calib::kRadPerDeg;

/// How far a 3 x 3 matrix is from a rotation: max |R^T R - I| and |det R - 1|.
double rotationDefect(const Eigen::Matrix3d& r) {
  return std::max((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), std::abs(r.determinant() - 1.0));
}

SensorCorrection readCorrection(const YamlReader& r, const YAML::Node& node) {
  r.expectKeys(node, "sensor_correction", {"scale", "matrix", "sigma"});
  SensorCorrection c;
  if (const YAML::Node scale = node["scale"]) {
    c.scale = r.number(scale, "sensor_correction.scale");
    if (!(*c.scale > 0.5 && *c.scale < 2.0)) r.fail(scale, "sensor_correction.scale", "must be a factor near 1");
    c.matrix = *c.scale * Eigen::Matrix3d::Identity();
  }
  if (const YAML::Node matrix = node["matrix"]) {
    c.matrix = r.matrix3(matrix, "sensor_correction.matrix");
    if ((c.matrix - c.matrix.transpose()).cwiseAbs().maxCoeff() > 1e-9 ||
        (c.matrix - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 0.5) {
      r.fail(matrix, "sensor_correction.matrix", "must be a symmetric stretch near the identity");
    }
    if (c.scale && (c.matrix - *c.scale * Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-9) {
      r.fail(matrix, "sensor_correction.matrix", "disagrees with sensor_correction.scale; give one of them");
    }
  }
  if (!node["scale"] && !node["matrix"]) r.fail(node, "sensor_correction", "needs scale or matrix");
  if (const YAML::Node sigma = node["sigma"]) c.sigma = r.number(sigma, "sensor_correction.sigma");
  return c;
}

void readUncertainty(const YamlReader& r, const YAML::Node& node, CalibrationFile& c) {
  if (node.IsNull()) return;  // not estimated (method paper)
  r.expectKeys(node, "uncertainty", {"rotation_deg", "translation_mm"});
  c.rotation_sigma_deg = r.number(r.required(node, "uncertainty", "rotation_deg"), "uncertainty.rotation_deg");
  c.translation_sigma_mm = r.vector3(r.required(node, "uncertainty", "translation_mm"), "uncertainty.translation_mm", "mm");
  if (*c.rotation_sigma_deg < 0 || (c.translation_sigma_mm->array() < 0).any()) {
    r.fail(node, "uncertainty", "1-sigma values cannot be negative");
  }
}

/// rotation, translation, matrix and quaternion_xyzw must describe the same transform.
void readTransform(const YamlReader& r, const YAML::Node& root, CalibrationFile& c) {
  const YAML::Node rotation = r.required(root, "", "rotation");
  c.target_T_sensor.rotation = r.matrix3(rotation, "rotation");
  if (rotationDefect(c.target_T_sensor.rotation) > 1e-6) {
    r.fail(rotation, "rotation", "is not a rotation matrix (orthonormal, determinant +1)");
  }
  c.target_T_sensor.translation_mm = r.vector3(r.required(root, "", "translation"), "translation", "mm");
  if (const YAML::Node matrix = root["matrix"]) {
    bool ok = matrix.IsSequence() && matrix.size() == 4;
    Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
    for (std::size_t i = 0; ok && i < 4; ++i) {
      ok = matrix[i].IsSequence() && matrix[i].size() == 4;
      for (std::size_t j = 0; ok && j < 4; ++j) {
        m(static_cast<int>(i), static_cast<int>(j)) = r.number(matrix[i][j], fmt::format("matrix[{}][{}]", i, j));
      }
    }
    if (!ok) r.fail(matrix, "matrix", "expected 4 rows of 4 numbers");
    Eigen::Matrix4d expected = Eigen::Matrix4d::Identity();
    expected.topLeftCorner<3, 3>() = c.target_T_sensor.rotation;
    expected.topRightCorner<3, 1>() = c.target_T_sensor.translation_mm;
    if ((m - expected).cwiseAbs().maxCoeff() > 1e-6) r.fail(matrix, "matrix", "disagrees with rotation and translation");
  }
  if (const YAML::Node quaternion = root["quaternion_xyzw"]) {
    if (!quaternion.IsSequence() || quaternion.size() != 4) r.fail(quaternion, "quaternion_xyzw", "expected [qx, qy, qz, qw]");
    Eigen::Quaterniond q(r.number(quaternion[3], "quaternion_xyzw[3]"), r.number(quaternion[0], "quaternion_xyzw[0]"),
                         r.number(quaternion[1], "quaternion_xyzw[1]"), r.number(quaternion[2], "quaternion_xyzw[2]"));
    if (std::abs(q.norm() - 1.0) > 1e-6 ||
        (q.normalized().toRotationMatrix() - c.target_T_sensor.rotation).cwiseAbs().maxCoeff() > 1e-6) {
      r.fail(quaternion, "quaternion_xyzw", "disagrees with rotation (or is not a unit quaternion)");
    }
  }
}

/// c_axis: the C axis of calibration.yaml version 2 (written by report_calibration_yaml.cpp).
/// An N x N covariance (rows of numbers, symmetric, positive semi-definite) at `key`.
template <int N>
Eigen::Matrix<double, N, N> readCovariance(const YamlReader& r, const YAML::Node& cov, const std::string& key) {
  Eigen::Matrix<double, N, N> m = Eigen::Matrix<double, N, N>::Zero();
  bool ok = cov.IsSequence() && cov.size() == N;
  for (std::size_t i = 0; ok && i < N; ++i) {
    ok = cov[i].IsSequence() && cov[i].size() == N;
    for (std::size_t j = 0; ok && j < N; ++j) {
      m(static_cast<int>(i), static_cast<int>(j)) = r.number(cov[i][j], fmt::format("{}[{}][{}]", key, i, j));
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eig(m);
  if (!ok || (m - m.transpose()).cwiseAbs().maxCoeff() > 1e-12 * std::max(1.0, m.cwiseAbs().maxCoeff()) ||
      eig.eigenvalues().minCoeff() < -1e-12 * std::max(1.0, eig.eigenvalues().maxCoeff())) {
    r.fail(cov, key, fmt::format("expected {} rows of {} numbers, symmetric and positive semi-definite", N, N));
  }
  return m;
}

/// `*sensor_after`: c_axis.sensor is after_c (the sensor turns with the tool); `*joint` its
/// joint_covariance when given (after_c only).
calib::ToolAxisResult readCAxis(const YamlReader& r, const YAML::Node& node, bool* sensor_after,
                                std::optional<Eigen::Matrix<double, 11, 11>>* joint) {
  r.expectKeys(node, "c_axis", {"sensor", "tcp_on_axis", "direction", "tilt_deg", "tilt_sigma_deg", "tilt_azimuth_deg",
                                "tcp_offset", "tcp_offset_sigma_mm", "radius_mm", "radius_sigma_mm", "encoder_scale",
                                "encoder_scale_sigma", "angles", "span_deg", "touch_noise_factor", "covariance",
                                "joint_covariance"});
  const YAML::Node sensor = r.required(node, "c_axis", "sensor");
  const std::string where = r.string(sensor, "c_axis.sensor");
  if (where != "before_c" && where != "after_c") {
    r.fail(sensor, "c_axis.sensor",
           "use before_c (the sensor on the Z carriage, only the tool turns) or after_c (the sensor turns with it)");
  }
  *sensor_after = where == "after_c";
  calib::ToolAxisResult a;
  a.status = calib::ToolAxisStatus::ok;
  if (const YAML::Node on = node["tcp_on_axis"]; on && r.boolean(on, "c_axis.tcp_on_axis")) {
    if (*sensor_after) {
      r.fail(on, "c_axis.tcp_on_axis", "is written for sensor: before_c only (after C the sensor's turn needs the axis)");
    }
    a.status = calib::ToolAxisStatus::tool_on_axis;
    return a;  // offset zero: the TCP stays put
  }
  const YAML::Node direction = r.required(node, "c_axis", "direction");
  a.direction_base = r.vector3(direction, "c_axis.direction");
  if (std::abs(a.direction_base.norm() - 1.0) > 1e-6 || a.direction_base.z() <= 0.5) {
    r.fail(direction, "c_axis.direction", "must be a unit vector near base +Z (the C axis turns about the gantry's Z)");
  }
  const YAML::Node offset = r.required(node, "c_axis", "tcp_offset");
  a.offset_mm = r.vector3(offset, "c_axis.tcp_offset", "mm");
  if (std::abs(a.offset_mm.dot(a.direction_base)) > 1e-6 * std::max(1.0, a.offset_mm.norm())) {
    r.fail(offset, "c_axis.tcp_offset", "must be perpendicular to c_axis.direction (the TCP's offset from the axis)");
  }
  const YAML::Node scale = r.required(node, "c_axis", "encoder_scale");
  a.encoder_scale = r.number(scale, "c_axis.encoder_scale");
  if (!(std::abs(std::abs(a.encoder_scale) - 1.0) < 0.5)) {
    r.fail(scale, "c_axis.encoder_scale", "must be near 1 (or near -1: C counted the other way)");
  }
  auto optional = [&](const char* key, double& value) {
    if (const YAML::Node n = node[key]) value = r.number(n, std::string("c_axis.") + key);
  };
  optional("tilt_deg", a.tilt_deg);
  optional("tilt_sigma_deg", a.tilt_sigma_deg);
  optional("tilt_azimuth_deg", a.tilt_azimuth_deg);
  optional("tcp_offset_sigma_mm", a.offset_sigma_mm);
  optional("radius_sigma_mm", a.radius_sigma_mm);
  optional("encoder_scale_sigma", a.encoder_scale_sigma);
  optional("span_deg", a.span_deg);
  optional("touch_noise_factor", a.touch_noise_factor);
  if (const YAML::Node cov = node["covariance"]) a.covariance = readCovariance<5>(r, cov, "c_axis.covariance");
  if (const YAML::Node cov = node["joint_covariance"]) {
    if (!*sensor_after) {
      r.fail(cov, "c_axis.joint_covariance", "is written for sensor: after_c only (before C the transform does not turn)");
    }
    *joint = readCovariance<11>(r, cov, "c_axis.joint_covariance");
  }
  a.radius_mm = a.offset_mm.norm();
  if (const YAML::Node n = node["angles"]) a.angles = r.integer(n, "c_axis.angles");
  return a;
}

}  // namespace

CalibrationFile parseCalibrationYaml(const std::string& text, const fs::path& file) {
  const auto r = YamlReader::throwing<CalibrationFileError>(file, " (see docs/outputs.md)");
  const YAML::Node root = r.load(text);
  if (YamlReader::isEmpty(root)) r.failFile("the file is empty; it should be a calibration.yaml written by gantrycal calibrate");
  r.expectKeys(root, "", {"format", "mounting", "transform", "units", "rotation", "translation", "matrix",
                          "quaternion_xyzw", "uncertainty", "sensor_correction", "best_effort", "robot_axes",
                          "controller_axes", "c_axis", "dataset", "created"});
  const YAML::Node format = r.required(root, "", "format");
  // Version 2 is version 1 and the C axis (docs/outputs.md); both are read.
  const std::string version = r.string(format, "format");
  if (version != "gantrycal-calibration/1" && version != "gantrycal-calibration/2") {
    r.fail(format, "format", "expected 'gantrycal-calibration/1' or '/2', got '" + format.Scalar() + "'");
  }
  CalibrationFile c;
  c.file = file;
  const YAML::Node mounting = r.required(root, "", "mounting");
  const std::string m = r.string(mounting, "mounting");
  if (m != "eye_in_hand" && m != "eye_to_hand") r.fail(mounting, "mounting", "use eye_in_hand or eye_to_hand");
  c.eye_to_hand = m == "eye_to_hand";
  c.transform = c.eye_to_hand ? "base_T_sensor" : "tool_T_sensor";
  const YAML::Node transform = r.required(root, "", "transform");
  if (r.string(transform, "transform") != c.transform) {
    r.fail(transform, "transform", "a " + m + " calibration holds " + c.transform + ", not '" + transform.Scalar() + "'");
  }
  if (const YAML::Node units = root["units"]; units && r.string(units, "units") != "mm") {
    r.fail(units, "units", "only mm is written by gantrycal");
  }
  readTransform(r, root, c);
  if (const YAML::Node u = root["uncertainty"]) readUncertainty(r, u, c);
  if (const YAML::Node sc = root["sensor_correction"]) c.sensor_correction = readCorrection(r, sc);
  if (const YAML::Node be = root["best_effort"]) c.best_effort = r.boolean(be, "best_effort");
  // controller_axes is derived (the transform in the controller's axes, for a person to read).
  if (const YAML::Node axes = root["robot_axes"]) {
    std::vector<std::string> entries;
    if (axes.IsSequence()) {
      for (std::size_t i = 0; i < axes.size(); ++i) entries.push_back(r.string(axes[i], "robot_axes"));
    }
    std::string why = "expected a list of 3 axes, e.g. [x, y, -z]";
    const auto parsed = calib::parseRobotAxes(entries, &why);
    if (!axes.IsSequence() || !parsed) r.fail(axes, "robot_axes", why);
    c.robot_axes = *parsed;
  }
  if (const YAML::Node axis = root["c_axis"]) {
    if (version == "gantrycal-calibration/1") {
      r.fail(axis, "c_axis", "is a key of format gantrycal-calibration/2; a version 1 file has no C axis");
    }
    c.c_axis = readCAxis(r, axis, &c.c_sensor_after, &c.c_joint_covariance);
    if (c.c_sensor_after && c.eye_to_hand) {
      r.fail(axis["sensor"], "c_axis.sensor", "after_c is a sensor on the head; an eye_to_hand sensor does not turn with C");
    }
  }
  return c;
}

CalibrationFile loadCalibrationFile(const fs::path& file) {
  std::string text;
  try {
    text = readFile(file);
  } catch (const std::runtime_error& e) {
    throw CalibrationFileError(e.what());
  }
  return parseCalibrationYaml(text, file);
}

std::string_view toString(ExportFormat format) {
  switch (format) {
    case ExportFormat::yaml: return "yaml";
    case ExportFormat::tf2: return "tf2";
    case ExportFormat::easy_handeye2: return "easy_handeye2";
    case ExportFormat::urdf: return "urdf";
    case ExportFormat::opencv: return "opencv";
    case ExportFormat::fanuc: return "fanuc";
    case ExportFormat::kuka: return "kuka";
    case ExportFormat::abb: return "abb";
    case ExportFormat::ur: return "ur";
  }
  return "unknown";
}

namespace {
constexpr ExportFormat kFormats[] = {ExportFormat::yaml,   ExportFormat::tf2,   ExportFormat::easy_handeye2,
                                     ExportFormat::urdf,   ExportFormat::opencv, ExportFormat::fanuc,
                                     ExportFormat::kuka,   ExportFormat::abb,   ExportFormat::ur};
}  // namespace

std::optional<ExportFormat> parseExportFormat(std::string_view text) {
  for (const ExportFormat f : kFormats) {
    if (text == toString(f)) return f;
  }
  return std::nullopt;
}

const std::vector<ExportFormat>& allExportFormats() {
  static const std::vector<ExportFormat> all(std::begin(kFormats), std::end(kFormats));
  return all;
}

std::string checkExportFormat(const std::string& name) {
  return parseExportFormat(name) ? std::string() : "unknown format '" + name + "'; the formats are " + exportFormatList();
}

std::string exportFormatList() {
  std::string list;
  for (const ExportFormat f : kFormats) list += (list.empty() ? "" : ", ") + std::string(toString(f));
  return list;
}

std::string exportFileName(ExportFormat format) {
  switch (format) {
    case ExportFormat::yaml: return "export-yaml.yaml";
    case ExportFormat::tf2: return "export-tf2.sh";
    case ExportFormat::easy_handeye2: return "export-easy_handeye2.calib";
    case ExportFormat::urdf: return "export-urdf.xml";
    case ExportFormat::opencv: return "export-opencv.yml";
    case ExportFormat::fanuc:
    case ExportFormat::kuka:
    case ExportFormat::abb:
    case ExportFormat::ur: return "export-" + std::string(toString(format)) + ".txt";
  }
  return "export.txt";
}

namespace {

/// Fixed-point text of `v` with `decimals` digits, never "-0.000".
std::string fixed(double v, int decimals) {
  std::string s = fmt::format("{:.{}f}", v, decimals);
  if (s.find_first_not_of("-0.") == std::string::npos && s[0] == '-') s.erase(0, 1);
  return s;
}
// mm and degrees with 6 decimals, metres and radians with 9, quaternions with 9: at least
// 0.001 mm and 0.0001 deg everywhere (docs/outputs.md).
std::string mm(double v) { return fixed(v, 6); }
std::string metres(double v_mm) { return fixed(v_mm / 1000.0, 9); }
std::string deg(double v_rad) { return fixed(v_rad / kRadPerDeg, 6); }
std::string rad(double v) { return fixed(v, 9); }
std::string unit(double v) { return fixed(v, 9); }

std::string yamlText(const calib::RigidTransform& x, const std::string& name, const std::string& parent,
                     const std::string& child, const std::optional<SensorCorrection>& correction) {
  const Eigen::Quaterniond q = calib::quaternionFromRotation(x.rotation);
  const Eigen::Matrix3d& r = x.rotation;
  std::ostringstream os;
  os << "# " << name << ": p_" << parent << " = rotation * " << (correction ? "(C * p_" + child + ")" : "p_" + child)
     << " + translation (mm)\n";
  os << "rotation: [";
  for (int i = 0; i < 3; ++i) {
    os << (i ? ", " : "") << "[" << unit(r(i, 0)) << ", " << unit(r(i, 1)) << ", " << unit(r(i, 2)) << "]";
  }
  os << "]\n";
  os << "translation: [" << mm(x.translation_mm.x()) << ", " << mm(x.translation_mm.y()) << ", "
     << mm(x.translation_mm.z()) << "]\n";
  os << "quaternion_xyzw: [" << unit(q.x()) << ", " << unit(q.y()) << ", " << unit(q.z()) << ", " << unit(q.w()) << "]\n";
  if (correction) {
    os << "sensor_correction:                 # apply to the sensor's points first: p = C * p_sensor\n";
    if (correction->scale) os << "  scale: " << fixed(*correction->scale, 9) << "\n";
    const Eigen::Matrix3d& c = correction->matrix;
    os << "  matrix: [";
    for (int i = 0; i < 3; ++i) {
      os << (i ? ", " : "") << "[" << unit(c(i, 0)) << ", " << unit(c(i, 1)) << ", " << unit(c(i, 2)) << "]";
    }
    os << "]\n  sigma: " << fixed(correction->sigma, 9) << "\n";
  }
  return os.str();
}

std::string easyHandeyeText(const calib::RigidTransform& x, bool eye_to_hand, const std::string& parent,
                            const std::string& child, const std::string& base_frame) {
  // easy_handeye2's .calib file (its tests/data/*.calib): the transform from the robot frame
  // (effector for eye_in_hand, base for eye_on_base) to the tracking (sensor) base frame.
  const Eigen::Quaterniond q = calib::quaternionFromRotation(x.rotation);
  std::ostringstream os;
  os << "parameters:\n"
     << "  name: gantrycal\n"
     << "  calibration_type: " << (eye_to_hand ? "eye_on_base" : "eye_in_hand") << "\n"
     << "  robot_base_frame: " << (eye_to_hand ? parent : base_frame) << "\n"
     << "  robot_effector_frame: " << (eye_to_hand ? std::string("tool") : parent) << "\n"
     << "  tracking_base_frame: " << child << "\n"
     << "  tracking_marker_frame: board\n"
     << "  freehand_robot_movement: true\n"
     << "  move_group_namespace: /\n"
     << "  move_group: manipulator\n"
     << "transform:\n"
     << "  translation:\n"
     << "    x: " << metres(x.translation_mm.x()) << "\n"
     << "    y: " << metres(x.translation_mm.y()) << "\n"
     << "    z: " << metres(x.translation_mm.z()) << "\n"
     << "  rotation:\n"
     << "    x: " << unit(q.x()) << "\n"
     << "    y: " << unit(q.y()) << "\n"
     << "    z: " << unit(q.z()) << "\n"
     << "    w: " << unit(q.w()) << "\n";
  return os.str();
}

std::string openCvText(const calib::RigidTransform& x, const std::string& name) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = x.rotation;
  m.topRightCorner<3, 1>() = x.translation_mm;
  cv::Mat mat;
  cv::eigen2cv(m, mat);
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs << name << mat;
  return fs.releaseAndGetString();
}

/// A FileStorage key: letters, digits, '_' and '-', not starting with a digit.
std::string storageKey(std::string name) {
  for (char& ch : name) {
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-') ch = '_';
  }
  if (name.empty() || std::isdigit(static_cast<unsigned char>(name[0]))) name.insert(0, "T_");
  return name;
}

/// `lines` as comments in the notation's own syntax (each ending in a newline): '#' for shell,
/// YAML and URScript, XML comments for URDF, ';' for KUKA KRL, '!' for ABB RAPID and FANUC TP.
std::string commentLines(ExportFormat format, const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& line : lines) {
    switch (format) {
      case ExportFormat::urdf: {
        // XML forbids "--" inside a comment: each written as one dash.
        std::string text = line;
        for (std::size_t at = text.find("--"); at != std::string::npos; at = text.find("--", at)) text.erase(at, 1);
        out += "<!-- " + text + " -->\n";
        break;
      }
      case ExportFormat::kuka: out += "; " + line + "\n"; break;
      case ExportFormat::abb:
      case ExportFormat::fanuc: out += "! " + line + "\n"; break;
      default: out += "# " + line + "\n"; break;
    }
  }
  return out;
}

/// How far a point `distance_mm` from the sensor along its optical axis lands from where the
/// corrected calibration puts it when the correction C is left out: |(C - I) (0, 0, d)|.
double uncorrectedCostMm(const SensorCorrection& c, double distance_mm) {
  return ((c.matrix - Eigen::Matrix3d::Identity()) * Eigen::Vector3d(0, 0, distance_mm)).norm();
}

/// "scale 0.952740" or "matrix [[...], ...]".
std::string correctionText(const SensorCorrection& c) {
  if (c.scale) return "scale " + fixed(*c.scale, 6);
  std::string m = "matrix [";
  for (int i = 0; i < 3; ++i) {
    m += std::string(i ? ", " : "") + "[" + fixed(c.matrix(i, 0), 6) + ", " + fixed(c.matrix(i, 1), 6) + ", " +
         fixed(c.matrix(i, 2), 6) + "]";
  }
  return m + "]";
}

}  // namespace

namespace {

/// exportCalibration's note on the C axis: after C the transform is in the tool frame that turns
/// with C; before C it holds at any angle while the TCP does not. nullopt without an axis measured.
std::optional<std::string> cAxisNote(const CalibrationFile& c, ExportFormat format) {
  if (c.c_axis && c.c_sensor_after) {
    // The sensor turns with the tool: the transform is the sensor in the tool frame that turns with C.
    const calib::ToolAxisResult& a = *c.c_axis;
    const Eigen::Vector3d u = c.robot_axes.toController(a.direction_base);
    const Eigen::Vector3d o = c.robot_axes.toController(a.offset_mm);
    return fmt::format(
        "{} also holds the C axis (c_axis), and the sensor turns with the tool about it: {} holds {} in the tool frame "
        "that turns with C (as the controller's tool frame at C = 0), so a tf tree puts it below the C joint (axis "
        "[{:.6f}, {:.6f}, {:.6f}], the TCP [{:.4f}, {:.4f}, {:.4f}] mm from it at C = 0{}); for a point the sensor saw "
        "at a C angle use `gantrycal locate --seen-c DEG`, for the TCP at one `--c DEG`",
        c.file.string(), toString(format), c.transform, u.x(), u.y(), u.z(), o.x(), o.y(), o.z(),
        c.robot_axes.identity() ? "" : " in the controller's axes");
  } else if (c.c_axis && c.c_axis->status == calib::ToolAxisStatus::ok) {
    // The sensor sits before C: the transform holds at any C angle; where the TCP goes does not.
    const calib::ToolAxisResult& a = *c.c_axis;
    const Eigen::Vector3d o = c.robot_axes.toController(a.offset_mm);
    return fmt::format(
        "{} also holds the C axis (c_axis): the TCP turns on a circle of {:.3f} mm about an axis tilted {:.3f} deg; {} "
        "holds only {}, which holds at any C angle. For the TCP at a C angle use `gantrycal locate --c DEG`, or give the "
        "controller the tool's offset from the C axis at C = 0, [{:.4f}, {:.4f}, {:.4f}] mm{}",
        c.file.string(), a.radius_mm, a.tilt_deg, toString(format), c.transform, o.x(), o.y(), o.z(),
        c.robot_axes.identity() ? "" : " in the controller's axes");
  }
  return std::nullopt;
}

}  // namespace

ExportResult exportCalibration(const CalibrationFile& c, const ExportOptions& options) {
  if (options.inverse && options.format == ExportFormat::easy_handeye2) {
    throw std::invalid_argument("easy_handeye2 stores the transform from the robot frame to the sensor; "
                                "--inverse does not apply to it");
  }
  const calib::RigidTransform x = options.inverse ? c.target_T_sensor.inverse() : c.target_T_sensor;
  const std::string target = c.targetFrame();
  // ROS's notations name the sensor by the frame its clouds carry (the optical frame).
  const bool ros = options.format == ExportFormat::tf2 || options.format == ExportFormat::easy_handeye2;
  const std::string sensor = ros ? kSensorOpticalFrame : "sensor";
  const std::string parent = !options.parent.empty() ? options.parent : options.inverse ? sensor : target;
  const std::string child = !options.child.empty() ? options.child : options.inverse ? target : sensor;
  const std::string name = parent + "_T_" + child;
  ExportResult out;
  // Only calibration.yaml's own notation carries the sensor's correction, and only forwards: any
  // other leaves out what calibration.yaml applies, so it is written only when asked for (issue 27).
  const bool carries_correction = options.format == ExportFormat::yaml && !options.inverse;
  std::string header;
  if (c.sensor_correction && !carries_correction) {
    const SensorCorrection& sc = *c.sensor_correction;
    const std::string format_name(toString(options.format));
    const std::string cost = fmt::format("puts a point 400 mm from the sensor {:.2f} mm off ({:.3f} mm per 100 mm of "
                                         "distance)",
                                         uncorrectedCostMm(sc, 400.0), uncorrectedCostMm(sc, 100.0));
    // Forwards the correction comes first (p = C p_sensor, then the transform); the inverse gives
    // points in the corrected sensor frame, which C^-1 takes back to the sensor's own.
    const std::string what = options.inverse ? "sensor_T_" + target : c.transform;  // whatever the frames' names
    const std::string apply = options.inverse
                                  ? "take every point it gives back to the sensor's own frame (p_sensor = C^-1 * p)"
                                  : "correct every sensor point first (p = C * p_sensor)";
    if (!options.rigid_part) {
      throw ExportRefused(
          c.file.string() + " corrects the sensor's lengths (sensor_correction: " + correctionText(sc) + "), which " +
          format_name + (options.inverse ? " with --inverse" : "") + " cannot hold: the rigid part of " + what +
          " alone " + cost + ". " +
          (options.inverse ? "Use `gantrycal locate` (it applies the correction)"
                           : "Use --format yaml (it carries the correction) or `gantrycal locate`") +
          ", have the sensor recalibrated, or export the rigid part knowingly with --rigid-part and " + apply);
    }
    header = commentLines(options.format,
                          {"gantrycal: the rigid part of " + what + " only (--rigid-part). " +
                               c.file.filename().string() + " also corrects the sensor's lengths, sensor_correction " +
                               correctionText(sc) + ":",
                           apply + "; uncorrected, it " + cost + "."});
    out.notes.push_back("this calibration corrects the sensor's lengths (sensor_correction in " + c.file.string() +
                        "); " + format_name + " holds only the rigid part of " + what + " (--rigid-part), and says so " +
                        "in a comment: " + apply + "; uncorrected, it " + cost);
  }
  if (!options.base_frame.empty() && (options.format != ExportFormat::easy_handeye2 || c.eye_to_hand)) {
    out.notes.push_back("--base-frame names easy_handeye2's robot_base_frame of an eye_in_hand calibration only; "
                        "ignored here" + std::string(c.eye_to_hand ? " (for eye_to_hand that frame is --parent)" : ""));
  }
  if (!c.robot_axes.identity()) {
    out.notes.push_back("the controller counts its axes as " + c.robot_axes.toString() +
                        " (robot_axes in " + c.file.string() + "); " + std::string(toString(options.format)) +
                        " holds the transform in the right-handed " + target +
                        " frame those axes map to, as every rotation must be" +
                        (c.robot_axes.leftHanded() ? " (the controller's own frame is left-handed)" : "") +
                        "; `gantrycal locate` gives points in the controller's axes");
  }
  if (auto note = cAxisNote(c, options.format)) out.notes.push_back(*note);
  const Eigen::Vector3d& t = x.translation_mm;
  const Eigen::Quaterniond q = calib::quaternionFromRotation(x.rotation);
  const Eigen::Vector3d rpy = calib::rpyFromRotation(x.rotation);
  switch (options.format) {
    case ExportFormat::yaml:
      out.text = yamlText(x, name, parent, child, carries_correction ? c.sensor_correction : std::nullopt);
      break;
    case ExportFormat::tf2:
      // A script (export-tf2.sh is written executable): the child must be the frame_id of the
      // sensor's clouds, so that tf2 puts them where the calibration does.
      out.text = "#!/bin/sh\n" +
                 commentLines(options.format,
                              {name + " from gantrycal (" + c.file.filename().string() + "): " +
                               (options.inverse ? parent : child) +
                               " must be the frame_id of the sensor's point clouds (its optical frame: x right, y down, z "
                               "forward); set it with " + (options.inverse ? "--parent" : "--child")}) +
                 "ros2 run tf2_ros static_transform_publisher --x " + metres(t.x()) + " --y " + metres(t.y()) +
                 " --z " + metres(t.z()) + " --qx " + unit(q.x()) + " --qy " + unit(q.y()) + " --qz " +
                 unit(q.z()) + " --qw " + unit(q.w()) + " --frame-id " + parent + " --child-frame-id " + child + "\n";
      break;
    case ExportFormat::easy_handeye2:
      out.text = easyHandeyeText(x, c.eye_to_hand, parent, child, options.base_frame.empty() ? "base" : options.base_frame);
      break;
    case ExportFormat::urdf:
      out.text = "<origin xyz=\"" + metres(t.x()) + " " + metres(t.y()) + " " + metres(t.z()) + "\" rpy=\"" +
                 rad(rpy.x()) + " " + rad(rpy.y()) + " " + rad(rpy.z()) + "\"/>\n";
      break;
    case ExportFormat::opencv: out.text = openCvText(x, storageKey(name)); break;
    case ExportFormat::fanuc:
      out.text = "X " + mm(t.x()) + " Y " + mm(t.y()) + " Z " + mm(t.z()) + " W " + deg(rpy.x()) + " P " +
                 deg(rpy.y()) + " R " + deg(rpy.z()) + "\n";
      break;
    case ExportFormat::kuka:
      out.text = "{X " + mm(t.x()) + ", Y " + mm(t.y()) + ", Z " + mm(t.z()) + ", A " + deg(rpy.z()) + ", B " +
                 deg(rpy.y()) + ", C " + deg(rpy.x()) + "}\n";
      break;
    case ExportFormat::abb:
      out.text = "[[" + mm(t.x()) + "," + mm(t.y()) + "," + mm(t.z()) + "],[" + unit(q.w()) + "," + unit(q.x()) +
                 "," + unit(q.y()) + "," + unit(q.z()) + "]]\n";
      break;
    case ExportFormat::ur: {
      const Eigen::Vector3d rv = calib::rotationVectorFromRotation(x.rotation);
      out.text = "p[" + metres(t.x()) + ", " + metres(t.y()) + ", " + metres(t.z()) + ", " + rad(rv.x()) + ", " +
                 rad(rv.y()) + ", " + rad(rv.z()) + "]\n";
      break;
    }
  }
  if (!header.empty()) {
    // After a script's shebang and after an OpenCV file's "%YAML:1.0" and "---", which come first.
    std::size_t at = 0;
    if (out.text.rfind("#!", 0) == 0) at = out.text.find('\n') + 1;
    if (out.text.rfind("%YAML", 0) == 0) {
      const std::size_t start = out.text.find("\n---");
      at = start == std::string::npos ? out.text.find('\n') + 1 : out.text.find('\n', start + 1) + 1;
    }
    out.text.insert(at, header);
  }
  return out;
}

namespace {

/// calibration.yaml's sensor after C as calib::TurningSensor (its joint covariance zero when absent).
calib::TurningSensor turningSensorOf(const CalibrationFile& c, const Eigen::Matrix3d& base_R_tool) {
  calib::TurningSensor sensor;
  sensor.base_R_tool = base_R_tool;
  sensor.tool_R_sensor = c.target_T_sensor.rotation;
  sensor.tool_t_sensor_mm = c.target_T_sensor.translation_mm;
  sensor.axis = *c.c_axis;
  if (c.c_joint_covariance) sensor.covariance = *c.c_joint_covariance;
  return sensor;
}

}  // namespace

Eigen::Vector3d controllerSigma(const CalibrationFile& c, const Eigen::Matrix3d& base_covariance_mm2) {
  const Eigen::Matrix3d m = c.robot_axes.baseFromController();
  return (m.transpose() * base_covariance_mm2 * m).diagonal().cwiseMax(0.0).cwiseSqrt();
}

std::optional<Eigen::Matrix3d> seenReachCovariance(const CalibrationFile& c, const Eigen::Vector3d& sensor_mm,
                                                   const Eigen::Matrix3d& base_R_tool, double seen_c_deg,
                                                   double reach_c_deg) {
  if (!c.c_sensor_after || !c.c_axis || !c.c_joint_covariance) return std::nullopt;
  const Eigen::Vector3d corrected = c.sensor_correction ? Eigen::Vector3d(c.sensor_correction->matrix * sensor_mm)
                                                        : sensor_mm;
  return turningSensorOf(c, base_R_tool).locateCovariance(corrected, seen_c_deg, reach_c_deg);
}

LocatedPoint locatePoint(const CalibrationFile& c, const Eigen::Vector3d& sensor_mm, const Eigen::Vector3d& robot_mm,
                         const Eigen::Matrix3d& base_R_tool, std::optional<double> seen_c_deg) {
  const bool turning = c.c_sensor_after && c.c_axis && !c.eye_to_hand;
  if (turning && !seen_c_deg) {
    throw std::invalid_argument(c.file.string() +
                                ": the sensor turns with the C axis (c_axis.sensor: after_c), so where it sees a point "
                                "depends on the C angle: give the C angle it saw the point at (--seen-c DEG)");
  }
  if (!turning && seen_c_deg) {
    throw std::invalid_argument(c.file.string() + ": the sensor does not turn with a C axis (" +
                                (c.c_axis ? "c_axis.sensor: before_c" : "no c_axis") +
                                "): where it sees a point holds at any C angle; leave out --seen-c");
  }
  const Eigen::Vector3d corrected = c.sensor_correction ? Eigen::Vector3d(c.sensor_correction->matrix * sensor_mm)
                                                        : sensor_mm;
  const Eigen::Vector3d in_target = c.target_T_sensor.apply(corrected);
  const Eigen::Matrix3d base_R_target = c.eye_to_hand ? Eigen::Matrix3d::Identity() : base_R_tool;
  LocatedPoint out;
  const Eigen::Vector3d robot = c.eye_to_hand ? Eigen::Vector3d::Zero() : c.robot_axes.toBase(robot_mm);
  if (turning) {
    // After C (sensor_after_c.h (1)): the point as the sensor at C = 0 would put it, turned about
    // the axis; its covariance jointly from the transform's and the axis's errors.
    const calib::TurningSensor sensor = turningSensorOf(c, base_R_tool);
    out.base_mm = robot + sensor.locate(corrected, *seen_c_deg);
    out.controller_mm = c.robot_axes.toController(out.base_mm);
    if (c.c_joint_covariance) {
      const Eigen::Matrix3d cov_base = sensor.locateCovariance(corrected, *seen_c_deg);
      out.sigma_mm = cov_base.diagonal().cwiseMax(0.0).cwiseSqrt();
      out.controller_sigma_mm = controllerSigma(c, cov_base);
      out.covariance_mm2 = cov_base;
    }
    return out;
  }
  out.base_mm = robot + base_R_target * in_target;
  out.controller_mm = c.robot_axes.toController(out.base_mm);
  if (c.rotation_sigma_deg && c.translation_sigma_mm) {
    const Eigen::Matrix3d cov_target = calib::pointCovariance(c.target_T_sensor.rotation * corrected,
                                                              *c.translation_sigma_mm, *c.rotation_sigma_deg * kRadPerDeg);
    const Eigen::Matrix3d cov_base = base_R_target * cov_target * base_R_target.transpose();
    const Eigen::Matrix3d m = c.robot_axes.baseFromController();
    out.sigma_mm = cov_base.diagonal().cwiseSqrt();
    out.controller_sigma_mm = (m.transpose() * cov_base * m).diagonal().cwiseSqrt();
    out.covariance_mm2 = cov_base;
  }
  return out;
}

Eigen::Vector3d robotForTcp(const CalibrationFile& c, const Eigen::Vector3d& target_base_mm, double c_deg) {
  if (!c.c_axis) {
    throw std::invalid_argument(c.file.string() +
                                ": has no C axis (c_axis): calibrate a dataset with c_axis: {sensor: before_c} and "
                                "one marker touched at 4 or more C angles, or {sensor: after_c} with captures at 3 or "
                                "more C angles and a touch (docs/dataset-format.md, \"A C axis\")");
  }
  return c.robot_axes.toController(c.c_axis->robotFor(target_base_mm, c_deg));
}

Eigen::Vector3d robotForTcpSigma(const CalibrationFile& c, const Eigen::Matrix3d& target_covariance_mm2, double c_deg) {
  robotForTcp(c, Eigen::Vector3d::Zero(), c_deg);  // the same refusal without a C axis
  const Eigen::Matrix3d cov = target_covariance_mm2 + c.c_axis->tcpOffsetCovariance(c_deg);
  const Eigen::Matrix3d m = c.robot_axes.baseFromController();
  return (m.transpose() * cov * m).diagonal().cwiseMax(0.0).cwiseSqrt();
}

}  // namespace gantrycal::pipeline
