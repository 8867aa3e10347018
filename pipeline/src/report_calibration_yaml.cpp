// calibration.yaml (docs/outputs.md): the transform of a successful run, written with yaml-cpp so
// that every consumer (locate, export, other tools) reads it back as YAML.
#include <gantrycal/pipeline/report.h>

#include "report_common.h"

#include <yaml-cpp/yaml.h>

#include <initializer_list>
#include <stdexcept>
#include <string_view>

namespace gantrycal::pipeline {
namespace fs = std::filesystem;
using reporting::isoNow;
using reporting::quaternion;

namespace {

/// Writes `text` as a comment starting at column 35, where calibration.yaml has always put its
/// comments. `pending` counts what the emitter still owes the line before the comment (1: the
/// ':' of a key whose block value follows).
void alignedComment(YAML::Emitter& out, const std::string& text, std::size_t pending = 0) {
  constexpr std::size_t kColumn = 35;
  const std::string_view written(out.c_str(), out.size());
  const std::size_t newline = written.rfind('\n');
  const std::size_t column = written.size() - (newline == std::string_view::npos ? 0 : newline + 1) + pending;
  out.SetPreCommentIndent(column + 1 < kColumn ? kColumn - column : 1);
  out << YAML::Comment(text);
}

void emitRow(YAML::Emitter& out, std::initializer_list<double> values) {
  out << YAML::Flow << YAML::BeginSeq;
  for (const double v : values) out << v;
  out << YAML::EndSeq;
}

/// docs/outputs.md, c_axis: where the TCP goes as C turns, tcp(C) = robot + offset_at(C) (calib/c_axis/tool_axis.h (1)).
/// After C (calib/c_axis/sensor_after_c.h (1)) the sensor turns about the same axis: its comment says so.
/// `joint`: after C, the pose's and the axis's joint covariance (calib::TurningSensor's), else null.
void emitCAxis(YAML::Emitter& out, const calib::ToolAxisResult& a, bool sensor_after,
               const Eigen::Matrix<double, 11, 11>* joint) {
  out << YAML::Key << "c_axis" << YAML::Value;
  alignedComment(out, "the TCP at C: robot + (I - Rot(direction, encoder_scale * C)) (-tcp_offset)", 1);
  out << YAML::BeginMap << YAML::Key << "sensor" << YAML::Value << (sensor_after ? "after_c" : "before_c");
  if (sensor_after) {
    alignedComment(out, "the sensor turns with the tool: tool_T_sensor is at C = 0, the tool frame turns with C");
  }
  if (a.status == calib::ToolAxisStatus::tool_on_axis) {
    out << YAML::Key << "tcp_on_axis" << YAML::Value << true;
    alignedComment(out, "the TCP stays put as C turns: nothing to correct");
    out << YAML::EndMap;
    return;
  }
  const Eigen::Vector3d& u = a.direction_base;
  const Eigen::Vector3d& o = a.offset_mm;
  out << YAML::Key << "direction" << YAML::Value;
  emitRow(out, {u.x(), u.y(), u.z()});
  alignedComment(out, "the axis in base, unit");
  out << YAML::Key << "tilt_deg" << YAML::Value << a.tilt_deg;
  out << YAML::Key << "tilt_sigma_deg" << YAML::Value << a.tilt_sigma_deg;
  out << YAML::Key << "tilt_azimuth_deg" << YAML::Value << a.tilt_azimuth_deg;
  alignedComment(out, "where it leans, from base +X towards +Y");
  out << YAML::Key << "tcp_offset" << YAML::Value;
  emitRow(out, {o.x(), o.y(), o.z()});
  alignedComment(out, "the TCP from the axis at C = 0, base, mm");
  out << YAML::Key << "tcp_offset_sigma_mm" << YAML::Value << a.offset_sigma_mm;
  out << YAML::Key << "radius_mm" << YAML::Value << a.radius_mm;
  out << YAML::Key << "radius_sigma_mm" << YAML::Value << a.radius_sigma_mm;
  out << YAML::Key << "encoder_scale" << YAML::Value << a.encoder_scale;
  out << YAML::Key << "encoder_scale_sigma" << YAML::Value << a.encoder_scale_sigma;
  out << YAML::Key << "angles" << YAML::Value << a.angles;
  out << YAML::Key << "span_deg" << YAML::Value << a.span_deg;
  out << YAML::Key << "touch_noise_factor" << YAML::Value << a.touch_noise_factor;
  alignedComment(out, "the touches' scatter over their prior when above 1: the sigmas are widened by it");
  out << YAML::Key << "covariance" << YAML::Value;
  alignedComment(out, "of (tilt_x, tilt_y rad, a_1, a_2 mm, encoder_scale): calib/c_axis/tool_axis.h", 1);
  out << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < 5; ++i) {
    out << YAML::Flow << YAML::BeginSeq;
    for (int j = 0; j < 5; ++j) out << a.covariance(i, j);
    out << YAML::EndSeq;
  }
  out << YAML::EndSeq;
  if (joint) {
    out << YAML::Key << "joint_covariance" << YAML::Value;
    alignedComment(out,
                   "of (theta_x, theta_y, theta_z rad, tilt_x, tilt_y rad, a_1, a_2 mm, encoder_scale, v_1, v_2, "
                   "v_along mm): calib/c_axis/sensor_after_c.h, TurningSensor",
                   1);
    out << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < 11; ++i) {
      out << YAML::Flow << YAML::BeginSeq;
      for (int j = 0; j < 11; ++j) out << (*joint)(i, j);
      out << YAML::EndSeq;
    }
    out << YAML::EndSeq;
  }
  out << YAML::EndMap;
}

}  // namespace

std::string calibrationYaml(const CalibrationRun& run) {
  const calib::Calibration& s = *run.calibration();
  const Eigen::Matrix3d& r = s.rotation;
  const Eigen::Vector3d& t = s.translation_mm;
  const Eigen::Quaterniond q = quaternion(r);
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out.SetNullFormat(YAML::LowerNull);
  out << YAML::BeginMap;
  // docs/outputs.md: version 2 is version 1 and the C axis; a file without one stays version 1.
  const calib::ToolAxisResult* axis = run.measuredCAxis();
  out << YAML::Key << "format" << YAML::Value << (axis ? "gantrycal-calibration/2" : "gantrycal-calibration/1");
  // docs/outputs.md: eye_to_hand says so and names base_T_sensor; every other key is the same.
  const Mounting mounting = run.dataset.mounting;
  out << YAML::Key << "mounting" << YAML::Value << toString(mounting);
  out << YAML::Key << "transform" << YAML::Value << transformName(mounting);
  alignedComment(out, mounting == Mounting::eye_to_hand ? "p_base = rotation * p_sensor + translation"
                                                        : "p_tool = rotation * p_sensor + translation");
  out << YAML::Key << "units" << YAML::Value << "mm";
  out << YAML::Key << "rotation" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < 3; ++i) emitRow(out, {r(i, 0), r(i, 1), r(i, 2)});
  out << YAML::EndSeq;
  out << YAML::Key << "translation" << YAML::Value;
  emitRow(out, {t.x(), t.y(), t.z()});
  out << YAML::Key << "matrix" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < 3; ++i) emitRow(out, {r(i, 0), r(i, 1), r(i, 2), t(i)});
  out << YAML::Flow << YAML::BeginSeq << 0 << 0 << 0 << 1 << YAML::EndSeq << YAML::EndSeq;
  out << YAML::Key << "quaternion_xyzw" << YAML::Value;
  emitRow(out, {q.x(), q.y(), q.z(), q.w()});
  if (s.uncertainty) {
    out << YAML::Key << "uncertainty" << YAML::Value;
    alignedComment(out, "1 sigma, from the solve's own residuals", 1);
    out << YAML::BeginMap << YAML::Key << "rotation_deg" << YAML::Value << s.uncertainty->rotation_deg;
    out << YAML::Key << "translation_mm" << YAML::Value;
    emitRow(out, {s.uncertainty->translation_mm.x(), s.uncertainty->translation_mm.y(),
                  s.uncertainty->translation_mm.z()});
    out << YAML::EndMap;
  } else {
    out << YAML::Key << "uncertainty" << YAML::Value << YAML::Null;
    alignedComment(out, "not estimated by method '" + reporting::methodOf(run) + "'");
  }
  if (s.sensor_correction.applied) {
    // docs/outputs.md, sensor_correction: p = C * p_sensor, then p_tool = rotation * p + translation.
    const Eigen::Matrix3d& c = s.sensor_correction.matrix;
    out << YAML::Key << "sensor_correction" << YAML::Value;
    alignedComment(out, "apply to the sensor's points first: p = C * p_sensor", 1);
    out << YAML::BeginMap;
    if (!s.sensor_correction.full) out << YAML::Key << "scale" << YAML::Value << c(0, 0);
    out << YAML::Key << "matrix" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < 3; ++i) emitRow(out, {c(i, 0), c(i, 1), c(i, 2)});
    out << YAML::EndSeq;
    out << YAML::Key << "sigma" << YAML::Value << s.sensor_correction.sigma;
    out << YAML::EndMap;
  }
  if (s.best_effort) {
    out << YAML::Key << "best_effort" << YAML::Value << true;
    alignedComment(out, "the contacts disagree; see report.json");
  }
  const calib::RobotAxes& axes = run.dataset.robot_axes;
  if (run.dataset.robot_axes_given || !axes.identity()) {
    // docs/outputs.md, robot_axes: the transform above is in the right-handed frame; the same in
    // the controller's axes, p_controller = M^T p: a person's reading, locate converts itself.
    out << YAML::Key << "robot_axes" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (std::size_t i = 0; i < 3; ++i) {
      out << (std::string(axes.sign[i] < 0 ? "-" : "") + static_cast<char>('x' + axes.axis[i]));
    }
    out << YAML::EndSeq;
    alignedComment(out, "the controller's axes; the transform above is in the right-handed frame they map to");
    const Eigen::Matrix3d mt = axes.baseFromController().transpose();
    const Eigen::Matrix3d b = mounting == Mounting::eye_to_hand ? Eigen::Matrix3d::Identity() : run.dataset.base_R_tool;
    const Eigen::Matrix3d cm = mt * b * r;
    const Eigen::Vector3d ct = mt * b * t;
    out << YAML::Key << "controller_axes" << YAML::Value;
    alignedComment(out, mounting == Mounting::eye_to_hand
                            ? "p_controller = matrix * p_sensor + translation"
                        : run.after_c ? "p_controller = robot + matrix * p_sensor + translation, at C = 0 (locate --seen-c)"
                                      : "p_controller = robot + matrix * p_sensor + translation",
                   1);
    out << YAML::BeginMap << YAML::Key << "matrix" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < 3; ++i) emitRow(out, {cm(i, 0), cm(i, 1), cm(i, 2)});
    out << YAML::EndSeq;
    out << YAML::Key << "translation" << YAML::Value;
    emitRow(out, {ct.x(), ct.y(), ct.z()});
    out << YAML::EndMap;
  }
  if (axis) {
    const bool after = run.after_c.has_value();
    emitCAxis(out, *axis, after, after && run.after_c->uncertainty ? &run.after_c->joint_covariance : nullptr);
  }
  out << YAML::Key << "dataset" << YAML::Value << YAML::DoubleQuoted
      << fs::absolute(run.dataset.file).lexically_normal().string();
  out << YAML::Key << "created" << YAML::Value << isoNow();
  out << YAML::EndMap;
  if (!out.good()) throw std::runtime_error("cannot write calibration.yaml: " + out.GetLastError());
  return std::string(out.c_str()) + "\n";
}

}  // namespace gantrycal::pipeline
