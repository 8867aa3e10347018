// The result type both solves fill (common/calibration.h).
#include "gantrycal/calib/common/calibration.h"

#include "gantrycal/calib/angles.h"

#include "common/text.h"

#include <algorithm>
#include <cmath>

namespace gantrycal::calib {

const char* statusName(Status status) {
  switch (status) {
    case Status::ok: return "ok";
    case Status::invalid_input: return "invalid_input";
    case Status::insufficient_data: return "insufficient_data";
    case Status::units_mismatch: return "units_mismatch";
    case Status::degenerate_motion: return "degenerate_motion";
    case Status::collinear_touches: return "collinear_touches";
    case Status::no_contact_consensus: return "no_contact_consensus";
    case Status::sensor_scale_mismatch: return "sensor_scale_mismatch";
    case Status::checks_disagree: return "checks_disagree";
    case Status::inconsistent_moves: return "inconsistent_moves";
    case Status::mirrored_frame: return "mirrored_frame";
    case Status::board_moved: return "board_moved";
  }
  return "unknown";
}

bool isBadInput(Status status) {
  return status == Status::invalid_input || status == Status::units_mismatch || status == Status::mirrored_frame;
}

const char* warningKindName(WarningKind kind) {
  switch (kind) {
    case WarningKind::capture_unshared: return "capture_unshared";
    case WarningKind::capture_left_out: return "capture_left_out";
    case WarningKind::paper_captures: return "paper_captures";
    case WarningKind::paper_moves: return "paper_moves";
    case WarningKind::units_scale: return "units_scale";
    case WarningKind::units_not_checked: return "units_not_checked";
    case WarningKind::rotation_fit_fallback: return "rotation_fit_fallback";
    case WarningKind::rotation_outliers: return "rotation_outliers";
    case WarningKind::outlier_captures: return "outlier_captures";
    case WarningKind::sensor_corrected: return "sensor_corrected";
    case WarningKind::gantry_axes: return "gantry_axes";
    case WarningKind::axes_not_compensated: return "axes_not_compensated";
    case WarningKind::axes_compensated: return "axes_compensated";
    case WarningKind::contact_unseen: return "contact_unseen";
    case WarningKind::contact_left_out: return "contact_left_out";
    case WarningKind::best_effort: return "best_effort";
    case WarningKind::single_contact: return "single_contact";
    case WarningKind::few_contacts: return "few_contacts";
    case WarningKind::few_noise_dof: return "few_noise_dof";
    case WarningKind::refinement_limit: return "refinement_limit";
    case WarningKind::refinement_failed: return "refinement_failed";
    case WarningKind::check_unseen: return "check_unseen";
    case WarningKind::checks_accepted: return "checks_accepted";
    case WarningKind::sensor_vs_touches: return "sensor_vs_touches";
    case WarningKind::handedness_unverified: return "handedness_unverified";
    case WarningKind::c_encoder: return "c_encoder";
    case WarningKind::c_turn_small: return "c_turn_small";
    case WarningKind::contacts_scatter: return "contacts_scatter";
    case WarningKind::depth_shear: return "depth_shear";
  }
  return "unknown";
}

Uncertainty uncertaintyOf(const Matrix6d& covariance) {
  Uncertainty u;
  u.covariance = covariance;
  u.rotation_deg = std::sqrt(std::max(0.0, covariance.topLeftCorner<3, 3>().trace())) * kDegPerRad;
  for (int i = 0; i < 3; ++i) {
    u.rotation_axis_deg(i) = std::sqrt(std::max(0.0, covariance(i, i))) * kDegPerRad;
    u.translation_mm(i) = std::sqrt(std::max(0.0, covariance(3 + i, 3 + i)));
  }
  return u;
}

Eigen::Isometry3d Calibration::transform() const {
  Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
  x.linear() = rotation;
  x.translation() = translation_mm;
  return x;
}

std::vector<std::string> Calibration::warningMessages() const {
  std::vector<std::string> out;
  out.reserve(warnings.size());
  for (const Warning& w : warnings) out.push_back(w.message);
  return out;
}

void evaluateChecks(const std::vector<TouchedMarker>& checks, const Naming& naming, double contact_sigma_mm,
                    const std::function<std::optional<CheckPrediction>(int marker)>& predict,
                    Calibration& result, const std::vector<Eigen::Matrix3d>& measured_covariance_mm2) {
  int seen = 0;
  for (std::size_t c = 0; c < checks.size(); ++c) {
    CheckResult row;
    row.check = static_cast<int>(c);
    row.marker = checks[c].marker;
    row.measured_mm = checks[c].base_mm;
    const std::optional<CheckPrediction> p = predict(row.marker);
    if (!p) {
      result.warnings.push_back({WarningKind::check_unseen,
                                 naming.ofCheck(row.check) + " (" + naming.ofMarker(row.marker) +
                                     ") is not seen in any capture and is not evaluated",
                                 Concerns{{}, {row.marker}, {}, {row.check}, -1}});
      result.checks.push_back(row);
      continue;
    }
    row.captures = p->captures;
    row.predicted_mm = p->base_mm;
    row.error_mm = p->base_mm - row.measured_mm;
    row.error_norm_mm = row.error_mm.norm();
    Eigen::Matrix3d covariance = p->covariance_mm2;
    if (c < measured_covariance_mm2.size()) covariance += measured_covariance_mm2[c];
    row.predicted_sigma_mm = covariance.diagonal().cwiseSqrt();
    row.expected_error_mm = std::sqrt(covariance.trace() + 3.0 * contact_sigma_mm * contact_sigma_mm);
    result.check_mean_mm += row.error_norm_mm;
    result.check_max_mm = std::max(result.check_max_mm, row.error_norm_mm);
    result.check_expected_mm += row.expected_error_mm;
    ++seen;
    result.checks.push_back(row);
  }
  if (seen > 0) {
    result.check_mean_mm /= seen;
    result.check_expected_mm /= seen;
  }
}

bool gateCalibrationChecks(const std::vector<TouchedMarker>& checks, const CalibrationOptions& options,
                           double contact_sigma_mm, const std::string& what_to_check, Calibration& result) {
  using detail::num;
  if (result.checks.empty()) return true;
  CheckGateOptions gate_options;
  gate_options.contact_sigma_mm = contact_sigma_mm;
  gate_options.total_probability = options.check_total_probability;
  gate_options.single_probability = options.check_single_probability;
  const Naming& naming = options.naming;
  result.check_gate = gateChecks(result.checks, gate_options);
  const CheckGate& gate = *result.check_gate;
  if (gate.pass()) return true;
  const bool few = gate.verdict == CheckVerdict::few_checks_off;
  const std::vector<int>& named = few ? gate.off : gate.worst;
  const std::size_t shown = std::min<std::size_t>(named.size(), 3);
  std::string worst;
  for (std::size_t i = 0; i < shown; ++i) {
    const CheckResult& c = result.checks[static_cast<std::size_t>(named[i])];
    worst += (i ? ", " : "") + naming.ofCheck(c.check) + " (" +
             naming.ofMarker(checks[static_cast<std::size_t>(c.check)].marker) + ") " +
             num(c.error_norm_mm, c.error_norm_mm < 1.0 ? 3 : 1) + " mm off (expected " + num(c.expected_error_mm, 2) +
             " mm)";
  }
  const std::string message =
      few ? std::to_string(gate.off.size()) + " of " + std::to_string(gate.evaluated) +
                " checks disagree with the calibration far beyond their expected error while the others agree: " +
                worst + ". Those checks are wrong, not the calibration: a wrong marker index or a bad touch; check "
                "their [row, col] with `gantrycal inspect` and touch them again"
          : "the checks disagree with the calibration beyond their expected error (" +
                std::to_string(gate.evaluated) + " checks, mean " + num(result.check_mean_mm, 3) +
                " mm against an expected " + num(result.check_expected_mm, 3) + " mm): " + worst +
                ". The calibration is wrong: " + what_to_check;
  Concerns about;
  about.checks.assign(named.begin(), named.begin() + static_cast<std::ptrdiff_t>(shown));
  if (options.accept_check_failures) {
    result.warnings.push_back({WarningKind::checks_accepted, message + " (accepted: accept_check_failures)", about});
    return true;
  }
  result.status = Status::checks_disagree;
  result.message = message;
  result.concerns = about;
  return false;
}

}  // namespace gantrycal::calib
