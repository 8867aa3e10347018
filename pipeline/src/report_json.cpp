// report.json (docs/outputs.md): everything a run found, ok or not, as JSON; its captures array is
// also what `inspect` writes.
#include <gantrycal/pipeline/report.h>

#include <gantrycal/pipeline/refusal.h>

#include "report_common.h"

#include <fmt/format.h>

#include <set>
#include <utility>

namespace gantrycal::pipeline {
namespace fs = std::filesystem;
using nlohmann::json;
using reporting::finiteOrNull;
using reporting::isoNow;
using reporting::markerName;
using reporting::mat;
using reporting::methodOf;
using reporting::movesOf;
using reporting::outlierObservations;
using reporting::quaternion;
using reporting::vec;

namespace {

/// One capture of report.json's captures array: what its stages found, every marker with
/// whether the solve used it.
json captureJson(const Dataset& ds, const CaptureResult& c, const std::set<std::pair<int, int>>& outliers) {
  json markers = json::array();
  int used = 0;
  for (const auto& m : c.markers) {
    const bool is_used = m.valid() && !outliers.count({c.index, m.id});
    used += is_used ? 1 : 0;
    json entry = {{"marker", markerName(ds.board, m.id)},
                  {"uv", json::array({finiteOrNull(m.u), finiteOrNull(m.v)})},
                  {"sensor", json::array({finiteOrNull(m.x), finiteOrNull(m.y), finiteOrNull(m.z)})},
                  {"used", is_used},
                  {"status", std::string(toString(m.markerStatus()))}};
    if (m.valid() && !is_used) entry["status"] = "outlier";
    markers.push_back(entry);
  }
  json stages = json::object();
  for (const auto& s : c.stages) stages[s.stage] = {{"ok", s.ok}, {"seconds", s.seconds}};
  json cap = {{"id", c.id},
              {"ok", c.ok},
              {"markers_found", c.markers_found},
              {"markers_expected", c.markers_expected},
              {"markers_used", used},
              {"board_plane_rms_mm", c.plane_rms_mm},
              {"board_plane", {{"normal", vec(c.plane.normal)}, {"offset_mm", c.plane.offset_mm},
                               {"inliers", c.plane_inliers}, {"noise_mm", c.plane_noise_mm},
                               {"threshold_mm", c.plane_threshold_mm},
                               {"area_no_depth_share", c.board_area_no_depth_share},
                               {"segment", c.plane_segment >= 0 ? json(c.plane_segment) : json(nullptr)}}},
              {"planar_segments", c.segment_regions.size()},
              {"found_in", c.found_in_region < 0    ? json(nullptr)
                           : c.found_in_region == 0 ? json("whole image")
                                                    : json(fmt::format("segment {}", c.found_in_region - 1))},
              {"markers_off_plane", c.markers_off_plane},
              {"numbering_turn_deg", 90 * c.numbering_quarters},
              {"size", json::array({c.width, c.height})},
              {"valid_ratio", c.valid_ratio},
              {"depth_mm", json::array({c.depth_min_mm, c.depth_max_mm})},
              {"image", c.image_description},
              {"cloud_units", c.cloud_units},
              {"polarity", c.polarity ? std::string(toString(*c.polarity)) : std::string()},
              {"seconds", c.seconds},
              {"stages", stages},
              {"unusable", c.unusable},
              {"warnings", c.warnings},
              {"markers", markers}};
  if (!c.ok) {
    cap["error"] = c.error;
    cap["refusal"] = c.refusal;
  }
  return cap;
}

/// diagnostics.scales (docs/outputs.md): the three rulers. Null members: not measured.
json scalesJson(const CalibrationRun& run) {
  json scales = json::object();
  const auto& sensor = run.eye_in_hand ? run.eye_in_hand->sensor_scale : std::nullopt;
  scales["sensor_vs_robot"] = sensor ? json(sensor->sensor_vs_robot) : json(nullptr);
  scales["sensor_vs_robot_sigma"] = sensor ? json(sensor->sigma) : json(nullptr);
  scales["board_vs_declared"] = run.board_pitch ? json(run.board_pitch->ratio) : json(nullptr);
  scales["board_vs_declared_sigma"] = run.board_pitch ? json(run.board_pitch->sigma) : json(nullptr);
  // Without the robot as the ruler the board's ratio is the print's times the sensor's.
  scales["board_vs_declared_after_sensor_correction"] = run.board_pitch_corrected;
  if (sensor && sensor->full_measured) {
    scales["sensor_stretch"] = mat(sensor->stretch);
    scales["sensor_stretch_principal"] = vec(sensor->principal);
    scales["sensor_stretch_principal_sigma"] = vec(sensor->principal_sigma);
    scales["sensor_stretch_tested"] = sensor->full_tested;
  }
  if (sensor && sensor->depth_axis_measured) {
    // calib/eye_in_hand/sensor_scale.h (8): [across the optical axis, along it], and whether it stands in
    // for the full stretch.
    scales["sensor_stretch_depth_axis"] = {sensor->depth_axis_stretch(0), sensor->depth_axis_stretch(1)};
    scales["sensor_stretch_depth_axis_sigma"] = {sensor->depth_axis_sigma(0), sensor->depth_axis_sigma(1)};
    scales["sensor_stretch_depth_axis_explains"] = sensor->depth_axis_explains;
  }
  const calib::Calibration* solved = run.calibration();
  scales["sensor_corrected"] = solved && solved->sensor_correction.applied;
  if (solved && solved->sensor_correction.applied) {
    scales["sensor_correction"] = mat(solved->sensor_correction.matrix);
    scales["uncorrected_translation_shift_mm"] = solved->sensor_correction.uncorrected_translation_shift_mm;
  }
  return scales;
}

/// report.json rotation_fit: the displacement residuals, per capture pair and per marker.
json rotationFitJson(const Dataset& ds, const calib::SolveResult& s) {
  json outliers = json::array();
  for (const auto& o : s.outlier_observations) {
    outliers.push_back({{"capture", ds.captures[static_cast<std::size_t>(o.capture)].id},
                        {"marker", markerName(ds.board, o.marker)},
                        {"residual_mm", o.residual_mm},
                        {"residual_sigma", o.residual_sigma}});
  }
  json pairs = json::array();
  for (const auto& p : s.displacement.pairs) {
    pairs.push_back({{"captures", json::array({ds.captures[static_cast<std::size_t>(p.capture_a)].id,
                                               ds.captures[static_cast<std::size_t>(p.capture_b)].id})},
                     {"robot_move_mm", p.robot_move_mm},
                     {"markers", p.markers},
                     {"rms_mm", p.rms_mm},
                     {"max_mm", p.max_mm}});
  }
  json per_marker = json::array();
  for (const auto& m : s.displacement.markers) {
    per_marker.push_back({{"marker", markerName(ds.board, m.marker)}, {"pairs", m.pairs},
                          {"rms_mm", m.rms_mm}, {"max_mm", m.max_mm}});
  }
  return {{"residual_rms_mm", s.displacement.rms_mm},
          {"residual_max_mm", s.displacement.max_mm},
          {"outliers", outliers},
          {"pairs", pairs},
          {"markers", per_marker}};
}

/// report.json contacts: each contact's translation estimate against the consensus.
json contactsJson(const Dataset& ds, const calib::Calibration& s) {
  json contacts = json::array();
  for (const auto& c : s.contacts) {
    contacts.push_back({{"marker", markerName(ds.board, c.marker)},
                        {"captures", c.captures},
                        {"inlier", c.inlier},
                        {"residual_mm", c.residual_norm_mm},
                        {"residual_xyz_mm", vec(c.residual_mm)},
                        {"estimate_mm", vec(c.tool_t_sensor_mm)},
                        {"disagreement_mm", c.disagreement_mm},
                        {"disagreement_sigma", c.disagreement_sigma},
                        {"agrees_with", c.agrees_with},
                        {"nearest_mm", c.nearest_mm}});
  }
  return contacts;
}

/// report.json checks: each check against its prediction.
json checksJson(const Dataset& ds, const calib::Calibration& s) {
  json checks = json::array();
  for (std::size_t k = 0; k < s.checks.size(); ++k) {
    const calib::CheckResult& c = s.checks[k];
    checks.push_back({{"marker", markerName(ds.board, c.marker)},
                      {"captures", c.captures},
                      {"measured", vec(c.measured_mm)},
                      {"predicted", vec(c.predicted_mm)},
                      {"error_xyz_mm", vec(c.error_mm)},
                      {"error_mm", c.error_norm_mm},
                      {"predicted_sigma_xyz_mm", vec(c.predicted_sigma_mm)},
                      {"expected_error_mm", c.expected_error_mm}});
  }
  return checks;
}

/// diagnostics.moves: the robot's moves against what the sensor saw, per capture pair
/// (calib/eye_in_hand/move_consistency.h).
json movesJson(const Dataset& ds, const calib::SolveResult& s) {
  json move_pairs = json::array();
  for (const auto& p : s.moves.pairs) {
    move_pairs.push_back({{"captures", {ds.captures[static_cast<std::size_t>(p.a)].id, ds.captures[static_cast<std::size_t>(p.b)].id}},
                          {"robot_mm", p.robot_mm}, {"sensor_mm", p.sensor_mm}, {"error_mm", p.error_mm},
                          {"limit_mm", p.limit_mm}, {"consistent", p.consistent}});
  }
  json dropped = json::array();
  for (const int k : s.dropped_captures) dropped.push_back(ds.captures[static_cast<std::size_t>(k)].id);
  return {{"ok", s.moves.ok}, {"pairs", move_pairs}, {"dropped_captures", dropped},
          {"message", s.moves.message}};
}

/// check_gate: the checks against their predicted error (calib/common/check_gate.h).
json checkGateJson(const calib::CheckGate& g) {
  json off = json::array();
  for (const int k : g.off) off.push_back(k);
  return {{"pass", g.pass()}, {"verdict", calib::checkVerdictName(g.verdict)},
          {"evaluated", g.evaluated}, {"spread_statistic", g.statistic},
          {"spread_threshold", g.threshold}, {"common_statistic", g.common_statistic},
          {"common_threshold", g.common_threshold}, {"single_threshold", g.single_threshold},
          {"touch_sigma_mm", g.touch_sigma_mm}, {"off_checks", off}};
}

/// The fixed sensor's own diagnostics (calib/eye_to_hand/eye_to_hand.h) added to `report`: the real status,
/// the board model that ties every marker to the touched ones, each capture against the others,
/// the touches' spread.
void addEyeToHandJson(const Dataset& ds, const calib::EyeToHandResult& e, json& report) {
  report["solve"]["method"] = "eye_to_hand";
  json views = json::array();
  for (const auto& c : e.captures) {
    views.push_back({{"capture", ds.captures[static_cast<std::size_t>(c.capture)].id}, {"markers", c.markers},
                     {"shift_mm", vec(c.shift_mm)}, {"rms_mm", c.rms_mm}, {"sigma", c.sigma}, {"moved", c.moved}});
  }
  json suggested = json::array();
  for (const int m : e.suggested_markers) suggested.push_back(markerName(ds.board, m));
  // The robot's ruler here is the touches: the sensor's scale against them (calib/eye_to_hand/eye_to_hand.h).
  if (e.scale_measured) {
    report["diagnostics"]["scales"]["sensor_vs_robot"] = e.sensor_vs_touches;
    report["diagnostics"]["scales"]["sensor_vs_robot_sigma"] = e.sensor_vs_touches_sigma;
  }
  report["diagnostics"]["eye_to_hand"] = {
      {"board_model", {{"fitted", e.board.fitted}, {"markers", e.board.markers},
                       {"pitch_ratio", e.board.pitch_ratio}, {"residual_rms_mm", e.board.residual_rms_mm},
                       {"bias_sigma_mm", e.board.bias_sigma_mm}}},
      {"captures", views},
      {"touch_condition", finiteOrNull(e.touch_condition)},
      {"suggested_markers", suggested},
      {"contact_rms_mm", e.contact_rms_mm},
      {"sensor_vs_touches", e.scale_measured ? json(e.sensor_vs_touches) : json(nullptr)},
      {"sensor_vs_touches_sigma", e.scale_measured ? json(e.sensor_vs_touches_sigma) : json(nullptr)},
      {"noise", {{"sensor_used_mm", e.noise.sensor.used_mm}, {"sensor_measured_mm", e.noise.sensor.measured_mm},
                 {"contact_used_mm", e.noise.contact.used_mm}, {"contact_measured_mm", e.noise.contact.measured_mm},
                 {"contact_dof", e.noise.contact.dof}}}};
}
}  // namespace

json capturesJson(const Dataset& ds, const std::vector<CaptureResult>& captures,
                  const std::optional<calib::SolveResult>& solve) {
  const std::set<std::pair<int, int>> outliers = outlierObservations(solve);
  json out = json::array();
  for (const auto& c : captures) out.push_back(captureJson(ds, c, outliers));
  return out;
}

/// The axis's direction, tilt and encoder scale with their sigmas (both mountings' c_axis).
void axisDirectionJson(const calib::ToolAxisResult& a, json& out) {
  out["direction"] = vec(a.direction_base);
  out["tilt_deg"] = a.tilt_deg;
  out["tilt_sigma_deg"] = a.tilt_sigma_deg;
  out["tilt_azimuth_deg"] = a.tilt_azimuth_deg;
  out["encoder_scale"] = a.encoder_scale;
  out["encoder_scale_sigma"] = a.encoder_scale_sigma;
}

/// c_axis (docs/outputs.md): the C axis fitted to the contacts at several C angles, with each of
/// those touches' residual when the fit ran; the axis's numbers only when it succeeded.
json cAxisJson(const CalibrationRun& run) {
  const Dataset& ds = run.dataset;
  const calib::ToolAxisResult& a = *run.c_axis;
  json out = {{"sensor", "before_c"}, {"status", calib::toolAxisStatusName(a.status)}, {"message", a.message},
              {"angles", a.angles}, {"span_deg", a.span_deg}};
  if (a.ok()) {
    axisDirectionJson(a, out);
    out["tcp_offset"] = vec(a.offset_mm);
    out["tcp_offset_sigma_mm"] = a.offset_sigma_mm;
    out["radius_mm"] = a.radius_mm;
    out["radius_sigma_mm"] = a.radius_sigma_mm;
    out["touch_noise_factor"] = a.touch_noise_factor;
    json markers = json::array();
    for (std::size_t m = 0; m < a.markers.size() && m < a.marker_base_mm.size(); ++m) {
      if (!a.marker_base_mm[m].allFinite()) continue;
      markers.push_back({{"marker", markerName(ds.board, a.markers[m])}, {"base", vec(a.marker_base_mm[m])}});
    }
    out["markers"] = markers;
  }
  const bool fitted = a.ok() || a.status == calib::ToolAxisStatus::touches_disagree;
  if (fitted) {
    out["rms_mm"] = a.rms_mm;
    out["chi_square"] = a.chi_square;
    out["chi_square_threshold"] = a.chi_square_threshold;
    out["dof"] = a.dof;
    json touches = json::array();
    for (std::size_t k = 0; k < a.residual_mm.size() && k < run.c_axis_contacts.size(); ++k) {
      if (k < a.used.size() && !a.used[k]) continue;
      const auto i = static_cast<std::size_t>(run.c_axis_contacts[k]);
      if (i >= ds.contacts.size()) continue;
      touches.push_back({{"contact", "contacts[" + std::to_string(i) + "]"},
                         {"marker", markerName(ds.board, ds.board.index(ds.contacts[i].marker))},
                         {"c_deg", ds.contacts[i].c_deg.value_or(0.0)},
                         {"residual_mm", a.residual_mm[k].norm()}});
    }
    out["touches"] = touches;
  }
  return out;
}

/// c_axis of a sensor after C (docs/outputs.md): the axis as before C, what the captures measure
/// of the sensor's turn, and the encoder check per C angle.
json afterCJson(const CalibrationRun& run) {
  const Dataset& ds = run.dataset;
  const calib::SensorAfterCResult& r = *run.after_c;
  const calib::ToolAxisResult& a = r.axis;
  json out = {{"sensor", "after_c"},
              // ok; else the solve's reason, or its status when a later gate (the checks') refused.
              {"status", r.ok() ? std::string("ok")
                                : r.reason != calib::AfterCReason::none ? std::string(calib::afterCReasonName(r.reason))
                                                                       : std::string(calib::statusName(r.status))},
              {"message", r.message},
              {"angles", r.angles.size()},
              {"span_deg", r.span_deg},
              {"turn_deg", r.turn_deg},
              {"translation_fixed", r.translation_fixed}};
  // The axis once the fit ran (its tilt and scale also without a touch; its offset only with one).
  const bool fitted = a.ok() || r.reason == calib::AfterCReason::translation_unfixed;
  if (fitted) {
    axisDirectionJson(a, out);
    out["sensor_offset_from_axis"] = vec(r.sensor_offset_from_axis_mm);
    out["sensor_radius_mm"] = r.sensor_radius_mm;
    if (r.translation_fixed) {
      out["tcp_offset"] = vec(a.offset_mm);
      out["tcp_offset_sigma_mm"] = a.offset_sigma_mm;
      out["radius_mm"] = a.radius_mm;
      out["radius_sigma_mm"] = a.radius_sigma_mm;
    } else {
      out["tcp_offset"] = nullptr;
    }
    out["touch_noise_factor"] = r.touch_noise_factor;
    out["rms_mm"] = r.rms_mm;
    out["chi_square"] = r.chi_square;
    out["dof"] = r.dof;
  }
  json angles = json::array();
  for (const calib::AngleRow& row : r.angles) {
    json ids = json::array();
    for (const int k : row.captures) {
      if (k >= 0 && static_cast<std::size_t>(k) < ds.captures.size()) ids.push_back(ds.captures[static_cast<std::size_t>(k)].id);
    }
    json entry = {{"c_deg", row.c_deg}, {"captures", ids}};
    if (fitted) {
      entry["seen_turn_deg"] = row.seen_turn_deg;
      entry["residual_deg"] = row.residual_deg;
    }
    angles.push_back(entry);
  }
  out["encoder"] = angles;
  if (fitted) {
    json captures = json::array();
    for (std::size_t k = 0; k < ds.captures.size() && k < r.capture_rms_mm.size(); ++k) {
      json row = {{"capture", ds.captures[k].id}, {"c_deg", ds.captures[k].c_deg.value_or(0.0)},
                  {"rms_mm", r.capture_rms_mm[k]}};
      if (k < r.robot_correction_mm.size()) row["robot_correction"] = vec(r.robot_correction_mm[k]);
      captures.push_back(row);
    }
    out["captures"] = captures;
  }
  return out;
}

json cAxisReportJson(const CalibrationRun& run) {
  if (run.after_c) return afterCJson(run);
  if (run.c_axis) return cAxisJson(run);
  return nullptr;
}

json reportJson(const CalibrationRun& run) {
  const Dataset& ds = run.dataset;
  json report = {{"format", "gantrycal-report/1"},
                 {"ok", run.ok},
                 {"exit_code", run.exit_code},
                 {"dataset", fs::absolute(ds.file).lexically_normal().string()},
                 {"created", isoNow()}};
  if (!run.ok) {
    report["error"] = run.error;
    // The stable code (docs/refusals.md): what a script compares, not the message's words.
    const RefusalCode* refusal = findRefusal(run.refusal);
    report["refusal"] = {{"code", refusal ? refusal->code : "internal_error"},
                         {"what", refusal ? refusal->what : "no code was recorded for this failure"},
                         {"docs", "docs/refusals.md#" + std::string(refusal ? refusal->code : "internal_error")}};
  }
  report["captures"] = capturesJson(ds, run.captures, run.eye_in_hand);
  json warnings = run.warnings;
  report["warnings"] = warnings;
  json timings = json::object();
  for (const auto& [k, v] : run.timings_s) timings[k] = v;
  report["timings_s"] = timings;
  report["config"] = run.config.values();
  report["verdict"] = verdictJson(runVerdict(run));
  if (json c = cAxisReportJson(run); !c.is_null()) report["c_axis"] = std::move(c);
  const calib::Calibration* solved = run.calibration();
  if (!solved) {
    report["diagnostics"] = {{"scales", scalesJson(run)}};
    return report;
  }

  const calib::Calibration& s = *solved;
  const calib::SolveResult& m = movesOf(run);
  report["solve"] = {{"status", calib::statusName(s.status)},
                     {"method", methodOf(run)},
                     {"message", s.message},
                     {"refined", m.refined},
                     {"best_effort", s.best_effort},
                     {"translation_redundant", s.translation_redundant},
                     {"axes_compensated", m.axes_compensated}};
  if (s.ok()) {
    report["calibration"] = {{"transform", s.transformName()},
                             {"rotation", mat(s.rotation)},
                             {"translation", vec(s.translation_mm)}};
    const Eigen::Quaterniond q = quaternion(s.rotation);
    report["calibration"]["quaternion_xyzw"] = json::array({q.x(), q.y(), q.z(), q.w()});
    // The frame the transform is in: right-handed, the controller's axes as robot_axes maps them
    // (null: the controller's axes are base's).
    report["calibration"]["robot_axes"] =
        ds.robot_axes_given || !ds.robot_axes.identity() ? json(ds.robot_axes.toString()) : json(nullptr);
    if (s.uncertainty) {
      report["calibration"]["uncertainty"] = {{"rotation_deg", s.uncertainty->rotation_deg},
                                              {"rotation_axis_deg", vec(s.uncertainty->rotation_axis_deg)},
                                              {"translation_mm", vec(s.uncertainty->translation_mm)}};
    }
  } else {
    report["calibration"] = nullptr;
  }

  report["rotation_fit"] = rotationFitJson(ds, m);
  report["contacts"] = contactsJson(ds, s);
  report["checks"] = checksJson(ds, s);
  report["summary"] = {{"check_mean_mm", s.check_mean_mm},
                       {"check_max_mm", s.check_max_mm},
                       {"check_expected_mm", s.check_expected_mm},
                       {"checks", s.checks.size()}};
  report["diagnostics"] = {
      {"motion", {{"ok", m.motion.ok}, {"rank", m.motion.rank}, {"condition", finiteOrNull(m.motion.condition)},
                  {"rotation_sigma_deg", m.motion.rotation_sigma_deg}, {"message", m.motion.message}}},
      {"units", {{"ok", m.units.ok}, {"sensor_to_robot", m.units.sensor_to_robot},
                 {"message", m.units.message}}}};
  report["diagnostics"]["scales"] = scalesJson(run);
  if (m.moves.checked) report["diagnostics"]["moves"] = movesJson(ds, m);
  if (s.check_gate) report["check_gate"] = checkGateJson(*s.check_gate);
  if (m.axes) {
    report["diagnostics"]["gantry_axes"] = {{"scale_error_ppm", vec(m.axes->scale_error_ppm)},
                                            {"scale_sigma_ppm", vec(m.axes->scale_sigma_ppm)},
                                            {"squareness_deg", vec(m.axes->squareness_deg)},
                                            {"squareness_sigma_deg", vec(m.axes->squareness_sigma_deg)},
                                            {"fit_rms_mm", m.axes->fit_rms_mm}};
  }
  if (run.eye_to_hand) addEyeToHandJson(ds, *run.eye_to_hand, report);
  return report;
}

}  // namespace gantrycal::pipeline
