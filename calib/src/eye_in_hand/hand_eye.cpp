// The eye-in-hand solve (hand_eye.h): the core runs the steps once on a problem, one function
// each; the driver (solveHandEye, at the end) runs it again on a changed problem when a step asks
// for it (a capture left out, the sensor's points corrected, the gantry's axes compensated) and
// adds what each of those decisions established to the final result.
#include "gantrycal/calib/eye_in_hand/hand_eye.h"

#include "gantrycal/calib/angles.h"

#include "eye_in_hand/depth_shear.h"
#include "eye_in_hand/model.h"
#include "eye_in_hand/paper_method.h"
#include "common/text.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <string>

namespace gantrycal::calib {
namespace {

constexpr int kMaxContacts = 64;

/// A decision of a step that the driver carries out: the solve again on a changed problem.
struct Rerun {
  enum class Kind { drop_capture, correct_sensor, compensate_axes };
  Kind kind = Kind::drop_capture;
  SolveResult before;  ///< what the run that asked had established (moves, units, axes, ...)
  int capture = -1;    ///< drop_capture: the capture left out
  // correct_sensor: the scale measured, the correction applied, what the warning says.
  SensorScale scale;
  bool full = false;
  Eigen::Matrix3d correction = Eigen::Matrix3d::Identity();
  double shift_mm = 0.0;
  std::string warning;
  HandEyeProblem uncorrected;  ///< the problem before the correction
  std::vector<char> use;       ///< its observations not named outliers
  // compensate_axes: the axes the problem was compensated by.
  std::string compensated_warning;
};

/// Which of the driver's decisions a run may still ask for.
struct Plan {
  bool check_moves = true;    ///< step 2b, on the data as given
  bool measure_scale = true;  ///< step 3b
  bool compensate = true;     ///< step 5 with compensate_axes
};

/// One run of the core: its result, or the decision it stopped at.
struct CoreRun {
  SolveResult result;
  std::optional<Rerun> rerun;
};

/// A warning of `kind` in `result`.
void warn(SolveResult& result, WarningKind kind, std::string message, Concerns concerns = {}) {
  result.warnings.push_back({kind, std::move(message), std::move(concerns)});
}

using detail::num;
using detail::vec;

/// "contact 2 (marker 17)", as `naming` spells them.
std::string contactName(const HandEyeProblem& problem, const Naming& naming, int c) {
  return naming.ofContact(c) + " (" + naming.ofMarker(problem.contacts[c].marker) + ")";
}

/// "capture 1, capture 3", as `naming` spells them.
std::string captureList(const std::vector<int>& captures, const Naming& naming) {
  std::string names;
  for (const int k : captures) names += (names.empty() ? "" : ", ") + naming.ofCapture(k);
  return names;
}

/// The warning for captures that share no marker with another ("capture 1, capture 3").
std::string unsharedWarning(const std::string& captures) {
  return "no marker of " + captures + " is seen in another capture: not used for the rotation";
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

/// The solve stops with `status`: the message, what it concerns, no translation, no uncertainty.
void fail(SolveResult& result, Status status, std::string message, Concerns concerns = {}) {
  result.status = status;
  result.message = std::move(message);
  result.concerns = std::move(concerns);
  result.uncertainty.reset();
  result.translation_mm.setZero();
}

// ---- input checks -------------------------------------------------------------------------------

/// Empty when the data are well formed, otherwise what is wrong (and in `about` what it names).
std::string validateData(const HandEyeProblem& problem, const Naming& naming, Concerns* about) {
  const int captures = static_cast<int>(problem.robot_mm.size());
  for (int k = 0; k < captures; ++k) {
    if (!finite(problem.robot_mm[k])) {
      about->captures = {k};
      return naming.ofCapture(k) + ": robot position is not finite";
    }
  }
  const Eigen::Matrix3d& b = problem.base_R_tool;
  if (!b.allFinite() || (b.transpose() * b - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      b.determinant() < 0.0) {
    return "base_R_tool is not a rotation";
  }
  for (std::size_t o = 0; o < problem.observations.size(); ++o) {
    const MarkerObservation& ob = problem.observations[o];
    const auto where = [&] {
      *about = Concerns{{ob.capture}, {ob.marker}, {}, {}, static_cast<int>(o)};
      return "observation " + std::to_string(o) + " (" + naming.ofCapture(ob.capture) + ", " +
             naming.ofMarker(ob.marker) + ")";
    };
    if (ob.capture < 0 || ob.capture >= captures) {
      return where() + ": capture index out of range (" + std::to_string(captures) + " captures)";
    }
    if (!finite(ob.sensor_mm)) return where() + ": sensor position is not finite";
    if (!std::isfinite(ob.weight) || !(ob.weight > 0.0)) return where() + ": weight must be > 0";
  }
  for (std::size_t c = 0; c < problem.contacts.size(); ++c) {
    if (!finite(problem.contacts[c].base_mm)) {
      about->contacts = {static_cast<int>(c)};
      return naming.ofContact(static_cast<int>(c)) + ": base position is not finite";
    }
  }
  for (std::size_t c = 0; c < problem.checks.size(); ++c) {
    if (!finite(problem.checks[c].base_mm)) {
      about->checks = {static_cast<int>(c)};
      return naming.ofCheck(static_cast<int>(c)) + ": base position is not finite";
    }
  }
  if (problem.contacts.size() > static_cast<std::size_t>(kMaxContacts)) {
    return "at most " + std::to_string(kMaxContacts) + " contacts (got " +
           std::to_string(problem.contacts.size()) + ")";
  }
  if (std::string wrong = touchCovarianceProblem(problem.contact_covariance_mm2, problem.contacts.size(),
                                                 "contact_covariance_mm2");
      !wrong.empty()) {
    return wrong;
  }
  return touchCovarianceProblem(problem.check_covariance_mm2, problem.checks.size(), "check_covariance_mm2");
}

/// Empty when the options are usable, otherwise what is wrong.
std::string validateOptions(const SolveOptions& options) {
  const NoiseModel& n = options.noise;
  for (const double s : {n.sensor_sigma_mm, n.robot_sigma_mm, n.contact_sigma_mm}) {
    if (!std::isfinite(s) || !(s > 0.0)) return "noise priors must be finite and > 0";
  }
  if (!std::isfinite(options.loss_threshold_sigma) || options.loss_threshold_sigma < 0.0) {
    return "loss_threshold_sigma must be finite and >= 0 (0: the loss's default)";
  }
  for (const double s : {options.outlier_threshold_sigma,
                         options.consensus_threshold_sigma, options.motion.max_rotation_sigma_deg}) {
    if (!std::isfinite(s) || !(s > 0.0)) return "thresholds must be finite and > 0";
  }
  return {};
}

/// Empty when no marker is observed twice in one capture, otherwise which one.
std::string duplicateObservation(const HandEyeProblem& problem, const ObservationIndex& index,
                                 const Naming& naming, Concerns* about) {
  const auto& obs = problem.observations;
  for (const MarkerTrack& track : index.tracks) {
    for (int i = track.begin + 1; i < track.end; ++i) {
      const int capture = obs[index.order[i]].capture;
      if (capture == obs[index.order[i - 1]].capture) {
        about->captures = {capture};
        about->markers = {track.marker};
        return naming.ofMarker(track.marker) + " is observed twice in " + naming.ofCapture(capture);
      }
    }
  }
  return {};
}

// ---- 1. enough data -----------------------------------------------------------------------------

/// At least 3 captures that see common markers, and a contact. Captures that share no marker
/// are recorded (unshared_captures), named in a warning and left out of the rotation.
bool checkEnoughData(const HandEyeProblem& problem, const ObservationIndex& index, const SolveOptions& options,
                     SolveResult& result) {
  const Naming& naming = options.naming;
  const auto& obs = problem.observations;
  const int captures = static_cast<int>(problem.robot_mm.size());
  if (captures < 3) {
    fail(result, Status::insufficient_data,
         "the rotation needs at least 3 captures (a reference and moves in 2 directions); got " +
             std::to_string(captures));
    return false;
  }
  std::vector<char> shares(captures, 0);
  for (const MarkerTrack& track : index.tracks) {
    if (track.size() < 2) continue;
    for (int i = track.begin; i < track.end; ++i) shares[obs[index.order[i]].capture] = 1;
  }
  int sharing = 0;
  for (int k = 0; k < captures; ++k) {
    if (shares[k]) {
      ++sharing;
    } else {
      result.unshared_captures.push_back(k);
    }
  }
  const std::string lonely = captureList(result.unshared_captures, naming);
  if (sharing < 3) {
    fail(result, Status::insufficient_data,
         "the rotation needs at least 3 captures that see common markers; " + std::to_string(sharing) + " do" +
             (lonely.empty() ? std::string() : " (no marker of " + lonely + " is seen in another capture)"),
         Concerns{result.unshared_captures, {}, {}, {}, -1});
    return false;
  }
  if (!lonely.empty()) {
    warn(result, WarningKind::capture_unshared, unsharedWarning(lonely),
         Concerns{result.unshared_captures, {}, {}, {}, -1});
  }
  if (options.method == Method::paper) {
    if (auto note = detail::paperCapturesWarning(problem, naming)) warn(result, WarningKind::paper_captures, *note);
  }
  if (problem.contacts.empty()) {
    fail(result, Status::insufficient_data, "the translation needs at least one contact (a marker touched with the TCP)");
    return false;
  }
  return true;
}

/// A sensor whose points shear with depth (depth_shear.h): true, with result->axes and
/// result->depth_shear set, when findDepthShear finds it.
bool depthShear(const HandEyeProblem& problem, const ObservationIndex& index, const std::vector<char>& use,
                const NoiseModel& usual, SolveResult* result) {
  const std::optional<detail::DepthShearFinding> found = detail::findDepthShear(problem, index, use, usual);
  if (!found) return false;
  result->axes = found->axes;
  result->depth_shear = found->axes.depth_shear;
  result->depth_shear_explains = found->explains;
  return true;
}

// ---- 2b. robot moves against the sensor -------------------------------------------------------------

/// Every capture pair's move against what the sensor saw (move_consistency.h), in `result.moves`.
/// One capture off among enough others: the decision to solve without it (the capture named).
/// A mirrored robot frame: mirrored_frame. Any other disagreement: inconsistent_moves.
std::string turnedMessage(const TurnedCapture& turned, const Naming& naming);

std::optional<Rerun> checkMoves(const HandEyeProblem& problem, const ObservationIndex& index,
                                const SolveOptions& options, SolveResult& result) {
  const std::vector<char> all(problem.observations.size(), 1);
  result.moves = checkMoveConsistency(problem, index, all, options.noise, options.moves, options.naming);
  if (result.moves.ok) return std::nullopt;
  // A head turned in one capture breaks the moves too: named as such, not as its robot position.
  const std::optional<TurnedCapture> turned = result.moves.mirrored ? std::nullopt : turnedCapture(problem, index, all);
  if (result.moves.off && result.moves.off_droppable) {
    if (turned && turned->capture == *result.moves.off) result.moves.message = turnedMessage(*turned, options.naming);
    Rerun drop;
    drop.kind = Rerun::Kind::drop_capture;
    drop.capture = *result.moves.off;
    drop.before = result;
    return drop;
  }
  // The units' scale warning is the mistake's echo, not the sensor's scale.
  result.warnings.erase(std::remove_if(result.warnings.begin(), result.warnings.end(),
                                       [](const Warning& w) { return w.kind == WarningKind::units_scale; }),
                        result.warnings.end());
  Concerns about;
  if (result.moves.swapped) about.captures = {result.moves.swapped->first, result.moves.swapped->second};
  if (result.moves.off) about.captures = {*result.moves.off};
  if (turned) about.captures = {turned->capture};
  if (!result.moves.mirrored && !result.moves.swapped && !result.moves.off && !turned) {
    // No capture explains it: a sensor whose points shear with depth may (issue 26).
    NoiseModel usual = options.noise;
    usual.robot_sigma_mm = detail::kUsualRobotMm;
    if (depthShear(problem, index, all, usual, &result)) {
      const std::string& m = result.moves.message;
      // With spare dof the shear is the cause; with none (4 captures) one of several, the others kept.
      fail(result, Status::inconsistent_moves,
           result.depth_shear_explains
               ? m.substr(0, m.find("; no single capture")) + ": " + detail::depthShearCause(*result.axes, true)
               : m + "; or " + detail::depthShearCause(*result.axes, false));
      return std::nullopt;
    }
  }
  fail(result, result.moves.mirrored ? Status::mirrored_frame : Status::inconsistent_moves,
       turned ? turnedMessage(*turned, options.naming) : result.moves.message, about);
  return std::nullopt;
}

// ---- 3. rotation --------------------------------------------------------------------------------

/// Ours: robust weighted Procrustes over every pair of captures (rotation.h), the plain
/// least-squares one when the robust fit does not converge. The outliers are recorded in
/// `result`, named in its warnings and cleared in `use`.
std::optional<Eigen::Matrix3d> robustRotation(const HandEyeProblem& problem, const ObservationIndex& index,
                                              const SolveOptions& options, double loss_threshold,
                                              std::vector<char>& use, SolveResult& result) {
  const Naming& naming = options.naming;
  RotationFitOptions fit_options;
  fit_options.loss = options.loss;
  fit_options.loss_threshold_sigma = loss_threshold;
  fit_options.outlier_threshold_sigma = options.outlier_threshold_sigma;
  fit_options.min_scale_mm = 0.5 * std::hypot(options.noise.sensor_sigma_mm, options.noise.robot_sigma_mm);
  fit_options.max_iterations = std::max(options.max_iterations, 1) * 2;
  std::optional<RotationFit> fit = fitRotation(problem, index, fit_options);
  if (!fit && options.loss != RobustLoss::none) {
    fit_options.loss = RobustLoss::none;
    fit = fitRotation(problem, index, fit_options);
    if (fit) {
      warn(result, WarningKind::rotation_fit_fallback,
           std::string("the robust rotation fit (") + robustLossName(options.loss) +
               ") did not converge; the rotation is the plain least-squares one");
    }
  }
  if (!fit) return std::nullopt;
  result.outlier_observations = fit->outliers;
  result.outlier_markers = fit->outlier_markers;
  result.outlier_captures = fit->outlier_captures;
  for (const ObservationOutlier& o : fit->outliers) use[o.observation] = 0;
  if (!fit->outliers.empty()) {
    std::string names;
    for (const ObservationOutlier& o : fit->outliers) {
      names += (names.empty() ? "" : ", ") + naming.ofMarker(o.marker) + " in " + naming.ofCapture(o.capture) +
               " (" + num(o.residual_mm) + " mm)";
    }
    Concerns about;
    for (const ObservationOutlier& o : fit->outliers) {
      about.markers.push_back(o.marker);
      about.captures.push_back(o.capture);
    }
    warn(result, WarningKind::rotation_outliers, "outliers left out of the rotation: " + names, about);
  }
  if (!fit->outlier_captures.empty()) {
    warn(result, WarningKind::outlier_captures,
         "in " + captureList(fit->outlier_captures, naming) +
             " at least half of the markers disagree with the other captures; check the robot position and the "
             "cloud",
         Concerns{fit->outlier_captures, {}, {}, {}, -1});
  }
  return fit->tool_R_sensor;
}

/// The rotation to measure the noise with: the solved one; without one (moves in fewer than 2
/// directions) the plain Procrustes one, as any rotation that aligns the one direction leaves
/// the same residuals.
Eigen::Matrix3d rotationForNoise(const HandEyeProblem& problem, const ObservationIndex& index,
                                 const std::optional<Eigen::Matrix3d>& rotation) {
  if (rotation) return *rotation;
  const auto& obs = problem.observations;
  std::vector<double> weights(obs.size());
  for (std::size_t o = 0; o < obs.size(); ++o) weights[o] = obs[o].weight;
  const detail::Procrustes p = detail::procrustes(displacementCrossCovariance(problem, index, weights));
  return p.largest > 0.0 ? p.rotation : Eigen::Matrix3d::Identity();
}

// ---- 3b. the sensor's scale ----------------------------------------------------------------------

/// "0.49 % short", "0.12 % long".
std::string scaleWords(double sensor_vs_robot) {
  const double percent = (sensor_vs_robot - 1.0) * 100.0;
  return num(std::abs(percent), std::abs(percent) < 0.1 ? 3 : 2) + " % " + (percent < 0.0 ? "short" : "long");
}

/// The correction factor's own uncertainty added to a corrected solve's covariance: it moves t
/// along the mean sensor point (7).
void addScaleCovariance(const HandEyeProblem& problem, const SensorScale& s, bool full, SolveResult& corrected) {
  if (!corrected.ok() || !corrected.uncertainty) return;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const MarkerObservation& o : problem.observations) mean += o.sensor_mm;
  mean /= static_cast<double>(problem.observations.size());
  Matrix6d covariance = corrected.uncertainty->covariance;
  if (full && s.depth_axis_explains) {
    // (8): the lateral and the depth factor, independent, each along its part of the point.
    const Eigen::Vector3d lateral = corrected.rotation * Eigen::Vector3d(mean.x(), mean.y(), 0.0) *
                                    (s.depth_axis_sigma(0) / s.depth_axis_stretch(0));
    const Eigen::Vector3d depth = corrected.rotation * Eigen::Vector3d(0.0, 0.0, mean.z()) *
                                  (s.depth_axis_sigma(1) / s.depth_axis_stretch(1));
    covariance.block<3, 3>(3, 3) += lateral * lateral.transpose() + depth * depth.transpose();
  } else {
    const Eigen::Vector3d dt = corrected.rotation * mean * (s.sigma / s.sensor_vs_robot);
    covariance.block<3, 3>(3, 3) += dt * dt.transpose();
  }
  corrected.uncertainty = uncertaintyOf(covariance);
}

/// The sensor's scale against the robot's moves (sensor_scale.h), measured for the rigid
/// rotation: recorded in `result`; beyond its noise, the decision to solve on corrected sensor
/// points (returned), or with SensorScaleMode::fixed the failure (false in `*carry_on`).
std::optional<Rerun> sensorScale(const HandEyeProblem& problem, const ObservationIndex& index,
                                 const SolveOptions& options, const Eigen::Matrix3d& rotation,
                                 const std::vector<char>& use, bool allow_compensation, SolveResult& result,
                                 bool* carry_on) {
  *carry_on = true;
  // A scale error makes whole captures look like outliers of the rigid fit (their residual grows
  // with the move), so the first estimate uses every observation; the robust fit on the points it
  // corrects then names the real outliers, and the estimate without them is the one kept.
  std::vector<double> weights(problem.observations.size(), 0.0);
  for (std::size_t o = 0; o < weights.size(); ++o) weights[o] = problem.observations[o].weight;
  SensorScale s = estimateSensorScale(problem, index, rotation, weights, options.noise, options.sensor_scale);
  if (!s.measured) return std::nullopt;
  {
    const bool full_first = options.sensor_scale.mode == SensorScaleMode::automatic && s.full_measured;
    RotationFitOptions fit_options;
    fit_options.loss = options.loss == RobustLoss::none ? RobustLoss::huber : options.loss;
    fit_options.outlier_threshold_sigma = options.outlier_threshold_sigma;
    fit_options.min_scale_mm = 0.5 * std::hypot(options.noise.sensor_sigma_mm, options.noise.robot_sigma_mm);
    fit_options.max_iterations = std::max(options.max_iterations, 1) * 2;
    const std::optional<RotationFit> fit =
        fitRotation(correctSensorPoints(problem, s.correction(full_first)), index, fit_options);
    if (fit) {
      for (const ObservationOutlier& o : fit->outliers) weights[o.observation] = 0.0;
      s = estimateSensorScale(problem, index, fit->tool_R_sensor, weights, options.noise, options.sensor_scale);
      if (!s.measured) return std::nullopt;
    }
  }
  result.sensor_scale = s;
  // compensate_axes puts the linear error on the robot's side (the two cannot be told apart).
  if (options.compensate_axes && allow_compensation && s.full_measured) return std::nullopt;
  const SensorScaleMode mode = options.sensor_scale.mode;
  const bool anisotropic = s.full_measured && s.anisotropic;
  const bool full = mode == SensorScaleMode::automatic && anisotropic;
  if (!s.significant && !(anisotropic && mode != SensorScaleMode::uniform)) return std::nullopt;
  const Eigen::Matrix3d correction = s.correction(full || (mode == SensorScaleMode::fixed && anisotropic));
  const double shift = uncorrectedTranslationShiftMm(problem, rotation, correction);
  const std::string measured =
      anisotropic && mode != SensorScaleMode::uniform && s.depth_axis_explains
          ? "the sensor's depth scale differs from its lateral one: along its optical axis it measures " +
                scaleWords(s.depth_axis_stretch(1)) + ", across it " + scaleWords(s.depth_axis_stretch(0)) +
                " against the robot's moves (stretch " + num(s.depth_axis_stretch(1), 5) + " and " +
                num(s.depth_axis_stretch(0), 5) + ", 1 sigma " + num(s.depth_axis_sigma(1), 5) + " and " +
                num(s.depth_axis_sigma(0), 5) + ")"
      : anisotropic && mode != SensorScaleMode::uniform
          ? "the sensor's scale differs by direction: principal stretches " + vec(s.principal, 5) + " (1 sigma " +
                vec(s.principal_sigma, 5) +
                ") against the robot's moves (a gantry whose axes are off in scale or squareness looks the same; "
                "solve.compensate_axes=true puts it on the robot's side)"
           : "the sensor measures " + scaleWords(s.sensor_vs_robot) + " against the robot's moves (sensor vs robot " +
                 num(s.sensor_vs_robot, 5) + ", 1 sigma " + num(s.sigma, 5) + ")";
  if (mode == SensorScaleMode::fixed) {
    *carry_on = false;
    fail(result, Status::sensor_scale_mismatch,
         measured + "; with solve.sensor_scale=fixed the rigid model does not fit: uncorrected the translation is off "
                    "by about " + num(shift, 2) +
             " mm. Have the sensor's calibration checked, or let gantrycal correct it (solve.sensor_scale=auto)");
    return std::nullopt;
  }
  Rerun correct;
  correct.kind = Rerun::Kind::correct_sensor;
  correct.before = result;
  correct.scale = s;
  correct.full = full;
  correct.correction = correction;
  correct.shift_mm = shift;
  correct.uncorrected = problem;
  correct.use = use;
  // With 3 captures the uniform factor leaves the robot level 2 dof (sensor_scale.cpp, levels):
  // its sigma is the scale of a t(2) variable, which no finite allowance makes honest.
  const std::string few_dof =
      full || s.robot_dof >= 3 ? std::string()
      : s.robot_dof < 2        ? std::string("; its 1 sigma rests on the robot's prior alone and may be small: add a capture")
                               : "; its 1 sigma rests on the robot's noise from only " + std::to_string(s.robot_dof) +
                              " degrees of freedom (the scale takes 1 of 3 captures' 3) and may be small: add a capture";
  correct.warning = measured + "; corrected (sensor_correction in calibration.yaml); uncorrected the translation "
                               "would move by " + num(shift, 2) + " mm; have the sensor's calibration checked" + few_dof;
  return correct;
}

// ---- 4. noise and observability -----------------------------------------------------------------

/// "capture 'y' sees the board turned 2.00 deg ...": a gantry's head only translates.
std::string turnedMessage(const TurnedCapture& turned, const Naming& naming) {
  const Eigen::Vector3d& a = turned.axis_sensor;
  const std::string about = std::abs(a.z()) > 0.9 ? "about the sensor's optical axis (z)"
                            : std::abs(a.x()) > 0.9 ? "about the sensor's x axis"
                            : std::abs(a.y()) > 0.9 ? "about the sensor's y axis"
                                                    : "about the sensor's " + vec(a, 2);
  return naming.ofCapture(turned.capture) + " sees the board turned " + num(turned.turn_deg, 2) + " deg " + about +
         " against every other capture, which agree with each other: a gantry's head only translates, so the head "
         "(or the sensor on it) turned, or the board moved, before that capture; fix the sensor (or the board) and "
         "capture it again, or remove that capture";
}

/// A gantry's positions repeat to 0.01-0.05 mm: when the moves would fix the rotation at that
/// noise but the robot's measured noise is far above it, longer moves are not the answer -- the
/// data disagree with themselves (issue 26). The message then lists the likely causes, the
/// capture that fits worst first; empty when the moves are what is short.
std::string noiseNotMoves(const HandEyeProblem& problem, const ObservationIndex& index, const std::vector<char>& use,
                          const Eigen::Matrix3d& rotation, const NoiseModel& measured, const SolveOptions& options,
                          Concerns* about, SolveResult* result) {
  if (measured.robot_sigma_mm <= 3.0 * detail::kUsualRobotMm) return {};
  NoiseModel usual = measured;
  usual.robot_sigma_mm = detail::kUsualRobotMm;
  const auto covariance = displacementRotationCovariance(problem, index, use, rotation, usual);
  const MotionDiagnostics at_usual =
      analyzeMotion(problem, index, use, covariance, usual, options.motion, options.naming);
  if (!at_usual.ok) return {};
  const Naming& naming = options.naming;
  std::string text = "the robot's positions scatter " + num(measured.robot_sigma_mm, 2) +
                     " mm per axis about what the sensor saw, far above a gantry's usual 0.01-0.05 mm: the data "
                     "disagree with themselves (at the usual noise these moves fix the rotation to +-" +
                     num(at_usual.rotation_sigma_deg, 3) + " deg; longer moves are not the answer). Likely, in order: ";
  const bool sheared = depthShear(problem, index, use, usual, result);
  if (sheared) text += detail::depthShearCause(*result->axes, result->depth_shear_explains) + "; ";
  // Which capture: the one in the pairs whose move lengths disagree most (a mistyped number
  // lengthens or shortens every move to it); named only when it stands out from the next.
  const std::size_t n = problem.robot_mm.size();
  std::vector<double> score(n, 0.0), largest(n, 0.0);
  for (const PairMove& p : pairLengths(problem, index, use)) {
    for (const int k : {p.a, p.b}) {
      const auto at = static_cast<std::size_t>(k);
      score[at] += std::abs(p.error_mm);
      largest[at] = std::max(largest[at], std::abs(p.error_mm));
    }
  }
  std::vector<std::size_t> order(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return score[x] > score[y]; });
  if (n >= 2 && score[order[0]] > 1.3 * score[order[1]]) {
    const int worst = static_cast<int>(order[0]);
    text += "a mistyped robot position (" + naming.ofCapture(worst) +
            " fits worst: its moves' lengths are off by up to " + num(largest[order[0]], 2) +
            " mm; check its robot position); ";
    about->captures = {worst};
  } else if (n >= 2 && score[order[0]] > 0.0) {
    const int a = static_cast<int>(order[0]), b = static_cast<int>(order[1]);
    text += "a mistyped robot position (" + naming.ofCapture(a) + " or " + naming.ofCapture(b) +
            " fit worst, as alike as each other; check their robot positions); ";
    about->captures = {a, b};
  } else {
    text += "a mistyped robot position (check each capture's); ";
  }
  if (sheared && result->depth_shear_explains) about->captures.clear();  // no capture is to blame
  text += "the board moved between captures (check that it is fixed to the table); the head turned in a capture "
          "(a gantry's head only translates); the robot's positions are not where it stood (read them from the "
          "controller after it settled)";
  return text;
}

/// Measures the noise from the displacements (`*noise`: the noise used from here on) and checks
/// that the moves determine the rotation for it (`*rotation_covariance`, tool frame, rad^2).
bool checkObservability(const HandEyeProblem& problem, const ObservationIndex& index, const SolveOptions& options,
                        const std::optional<Eigen::Matrix3d>& rotation, const std::vector<char>& use,
                        SolveResult& result, NoiseModel* noise,
                        std::optional<Eigen::Matrix3d>* rotation_covariance) {
  result.noise = measureDisplacementNoise(problem, index, rotationForNoise(problem, index, rotation), use, options.noise);
  noise->sensor_sigma_mm = result.noise.sensor.used_mm;
  noise->robot_sigma_mm = result.noise.robot.used_mm;
  noise->contact_sigma_mm = result.noise.contact.used_mm;
  *rotation_covariance =
      rotation ? displacementRotationCovariance(problem, index, use, *rotation, *noise) : std::nullopt;
  // The refusal judges by the point estimates, not by the levels with Student's allowance
  // (NoiseLevel::estimate_mm): else the runs kept would be those whose noise came out low.
  NoiseModel point = *noise;
  point.sensor_sigma_mm = result.noise.sensor.estimate_mm;
  point.robot_sigma_mm = result.noise.robot.estimate_mm;
  const std::optional<Eigen::Matrix3d> point_covariance =
      rotation ? displacementRotationCovariance(problem, index, use, *rotation, point) : std::nullopt;
  result.motion = analyzeMotion(problem, index, use, point_covariance, point, options.motion, options.naming);
  if (!result.motion.ok || !rotation) {
    Concerns about;
    if (!result.motion.message.empty()) about.captures = {result.motion.suggested_from_capture};
    if (const std::optional<TurnedCapture> turned = turnedCapture(problem, index, use)) {
      result.motion.message = turnedMessage(*turned, options.naming);
      about.captures = {turned->capture};
    } else if (rotation && result.motion.problem == MotionProblem::too_short) {
      if (std::string noisy = noiseNotMoves(problem, index, use, *rotation, point, options, &about, &result);
          !noisy.empty()) {
        result.motion.message = std::move(noisy);
      } else if (point.robot_sigma_mm > detail::kUsualRobotMm && !result.motion.message.empty() &&
                 !estimateGantryAxes(problem, index, use, point, 10.0)) {
        // Moves in one plane cannot tell a noisy robot from a sensor whose points shear with depth
        // (a principal point off); longer moves in that plane would calibrate on the shear.
        result.motion.message += "; the robot's noise measured " + num(point.robot_sigma_mm, 3) +
                                 " mm is above a gantry's usual 0.01-0.05 mm, which a sensor whose points shear with "
                                 "depth (a principal point off) also makes and longer moves in this plane cannot "
                                 "tell: add two captures moved along Z by different lengths as well";
      }
    }
    fail(result, Status::degenerate_motion,
         result.motion.message.empty() ? std::string("the moves do not determine the rotation") : result.motion.message,
         about);
    if (!rotation) result.rotation.setIdentity();
    return false;
  }
  if (result.units.verdict == UnitsVerdict::not_checked) {
    warn(result, WarningKind::units_not_checked, "units not checked: the moves are too short to compare");
  }
  return true;
}

// ---- 5. gantry axes -----------------------------------------------------------------------------

/// The gantry's axes from >= 3 non-coplanar moves, in `result` and in a warning when notable.
/// With compensate_axes (and `allow_compensation`) the decision to solve in the axes-corrected
/// frame.
std::optional<Rerun> gantryAxes(const HandEyeProblem& problem, const ObservationIndex& index,
                                const SolveOptions& options, const std::vector<char>& use, const NoiseModel& noise,
                                bool allow_compensation, SolveResult& result) {
  NoiseModel axes_noise = noise;
  axes_noise.robot_sigma_mm = options.noise.robot_sigma_mm;
  result.axes = estimateGantryAxes(problem, index, use, axes_noise, result.motion.required_move_mm);
  const bool compensate = options.compensate_axes && allow_compensation;
  if (!result.axes) {
    if (compensate) {
      warn(result, WarningKind::axes_not_compensated,
           "solve.compensate_axes: the moves do not span three directions (add a move along Z); not compensated");
    }
    return std::nullopt;
  }
  const AxisDiagnostics& a = *result.axes;
  bool notable = false;
  for (int i = 0; i < 3; ++i) {
    notable |= std::abs(a.scale_error_ppm(i)) > std::max(3.0 * a.scale_sigma_ppm(i), 100.0);
    notable |= std::abs(a.squareness_deg(i)) > std::max(3.0 * a.squareness_sigma_deg(i), 0.005);
  }
  if (notable && !options.compensate_axes) {
    warn(result, WarningKind::gantry_axes,
         "gantry axes: scale error X, Y, Z " + vec(a.scale_error_ppm, 0) + " ppm (1 sigma " +
             vec(a.scale_sigma_ppm, 0) + "), squareness XY, XZ, YZ " + vec(a.squareness_deg, 4) + " deg (1 sigma " +
             vec(a.squareness_sigma_deg, 4) + "); solve.compensate_axes=true corrects them");
  }
  if (!compensate) return std::nullopt;
  Rerun compensated;
  compensated.kind = Rerun::Kind::compensate_axes;
  compensated.before = result;
  compensated.compensated_warning =
      "solved in the axes-corrected base frame: robot positions, contacts and checks mapped through the fitted "
      "axes (the true move of each commanded one) about " + options.naming.ofCapture(0);
  return compensated;
}

// ---- 6. translation -----------------------------------------------------------------------------

/// What the contacts say about t, and which of them it rests on.
struct Translation {
  std::vector<double> position_weights;  ///< per observation; 0 for the rotation's outliers
  std::vector<ContactEstimate> estimates;  ///< (4) of every contact, translation.h
  std::vector<int> usable;                 ///< contacts whose marker is seen
  ContactConsensus consensus;
  std::vector<int> inliers;  ///< contacts t rests on
  Eigen::Vector3d tool_t_sensor_mm = Eigen::Vector3d::Zero();
  bool best_effort = false;  ///< no consensus: t is the contacts' geometric median
};

/// Every contact's estimate (4); contacts whose marker is not seen are named and not used.
bool estimateContacts(const HandEyeProblem& problem, const ObservationIndex& index, const Naming& naming,
                      const Eigen::Matrix3d& rotation, const std::vector<char>& use, const NoiseModel& noise,
                      SolveResult& result, Translation* t) {
  const auto& obs = problem.observations;
  t->position_weights.assign(obs.size(), 0.0);
  for (std::size_t o = 0; o < obs.size(); ++o) t->position_weights[o] = use[o] ? obs[o].weight : 0.0;
  t->estimates = estimateContactTranslations(problem, index, rotation, t->position_weights, noise);
  Concerns unseen;
  for (const ContactEstimate& e : t->estimates) {
    if (e.usable) {
      t->usable.push_back(e.contact);
    } else {
      unseen.contacts.push_back(e.contact);
      warn(result, WarningKind::contact_unseen,
           contactName(problem, naming, e.contact) + " is not seen in any capture and is not used",
           Concerns{{}, {e.marker}, {e.contact}, {}, -1});
    }
  }
  if (t->usable.empty()) {
    fail(result, Status::insufficient_data,
         "no touched marker is seen in any capture: the translation needs at least one contact on a marker the "
         "sensor sees",
         unseen);
    return false;
  }
  return true;
}

/// t from the contacts: the consensus (ours, outliers named), the mean (Method::paper), or
/// without consensus their geometric median, marked best effort.
void chooseTranslation(const HandEyeProblem& problem, const SolveOptions& options, const Eigen::Matrix3d& rotation,
                       const std::optional<Eigen::Matrix3d>& rotation_covariance, SolveResult& result,
                       Translation& t) {
  t.consensus = findContactConsensus(t.estimates, rotation, rotation_covariance.value_or(Eigen::Matrix3d::Zero()),
                                     ConsensusOptions{options.consensus_threshold_sigma, options.noise.contact_sigma_mm});
  result.contact_distance_mm = t.consensus.distance_mm;
  if (options.method == Method::paper) {
    t.tool_t_sensor_mm = detail::paperTranslation(t.estimates, t.usable);
    t.inliers = t.usable;
  } else if (t.consensus.found) {
    t.inliers = t.consensus.inliers;
    t.tool_t_sensor_mm = t.consensus.tool_t_sensor_mm;
    result.outlier_contacts = t.consensus.outliers;
    for (const int c : t.consensus.outliers) {
      warn(result, WarningKind::contact_left_out,
           contactName(problem, options.naming, c) + " disagrees with the consensus of " +
               std::to_string(t.inliers.size()) + " contacts by " +
               num((t.estimates[c].tool_t_sensor_mm - t.tool_t_sensor_mm).norm()) + " mm and is left out",
           Concerns{{}, {problem.contacts[c].marker}, {c}, {}, -1});
    }
  } else {
    std::vector<Eigen::Vector3d> points;
    for (const int c : t.usable) points.push_back(t.estimates[c].tool_t_sensor_mm);
    t.tool_t_sensor_mm = geometricMedian(points).value_or(combineContactTranslations(t.estimates, t.usable));
    t.best_effort = true;
  }
}

/// The contact noise measured from the spread of >= 3 agreeing contacts (into `result.noise`
/// and, with >= 6 degrees of freedom, into `noise`).
void measureContactNoise(const Translation& t, SolveResult& result, NoiseModel& noise) {
  // Each contact's estimate against the consensus, over its variance beside the touch's own (the
  // sensor's and robot's share, and what a correction adds, e.g. a C axis's offset at its angle):
  // the touch noise at which they scatter as chi-square(3 (n - 1)).
  std::vector<double> r2, other;
  for (const int c : t.inliers) {
    r2.push_back((t.estimates[c].tool_t_sensor_mm - t.tool_t_sensor_mm).squaredNorm());
    other.push_back(std::max(0.0, t.estimates[c].sigma_mm * t.estimates[c].sigma_mm -
                                      noise.contact_sigma_mm * noise.contact_sigma_mm));
  }
  const int dof = 3 * (static_cast<int>(t.inliers.size()) - 1);
  // The prior tested against the measurement, as the robot's (noise.h): with 4 contacts nu = 9.
  result.noise.contact = noiseLevel(result.noise.contact.prior_mm, noiseFromResiduals(r2, other, dof), dof, 6);
  noise.contact_sigma_mm = result.noise.contact.used_mm;
}

/// A stated 1 sigma that rests on the robot's level measured from few degrees of freedom
/// against its prior (noise.h) is said, with what would measure it better. The touches' level
/// needs no such warning: it is measured only from 3 or more agreeing contacts, nu >= 6.
void fewDofWarnings(SolveResult& result) {
  const std::string robot = fewDofWarning(result.noise.robot, "the robot's noise",
                                          "add a capture (4 or more) or set solve.robot_sigma_mm to the robot's "
                                          "repeatability");
  if (!robot.empty()) warn(result, WarningKind::few_noise_dof, robot);
}

/// One row per contact: its own estimate and how it agrees with the others (before refinement).
void contactRows(const Translation& t, double consensus_threshold_sigma, SolveResult& result) {
  const int n_contacts = static_cast<int>(t.estimates.size());
  result.contacts.resize(n_contacts);
  for (int c = 0; c < n_contacts; ++c) {
    ContactResult& row = result.contacts[c];
    const ContactEstimate& e = t.estimates[c];
    row.contact = c;
    row.marker = e.marker;
    row.captures = static_cast<int>(e.per_capture.size());
    if (!e.usable) continue;
    row.tool_t_sensor_mm = e.tool_t_sensor_mm;
    row.nearest_mm = INFINITY;
    for (const int d : t.usable) {
      if (d == c) continue;
      row.nearest_mm = std::min(row.nearest_mm, t.consensus.distance_mm(c, d));
      if (t.consensus.distance_sigma(c, d) <= consensus_threshold_sigma) ++row.agrees_with;
    }
    if (!std::isfinite(row.nearest_mm)) row.nearest_mm = 0.0;
    row.inlier = std::find(t.inliers.begin(), t.inliers.end(), c) != t.inliers.end();
  }
}

/// "\n  contact 0 (marker 3): 0.812 mm from the median ..." per usable contact.
std::string disagreementTable(const HandEyeProblem& problem, const Naming& naming,
                              const std::vector<ContactResult>& rows) {
  std::string table;
  for (const ContactResult& row : rows) {
    if (row.captures == 0) continue;
    table += "\n  " + contactName(problem, naming, row.contact) + ": " + num(row.disagreement_mm) +
             " mm from the median of the contacts, nearest other contact " + num(row.nearest_mm) +
             " mm, agrees with " + std::to_string(row.agrees_with);
  }
  return table;
}

/// Without consensus: no_contact_consensus, or with accept_best_effort a warning; then whether t
/// is redundant. Each contact's disagreement is with the best-effort t.
bool settleConsensus(const HandEyeProblem& problem, const SolveOptions& options, const Translation& t,
                     SolveResult& result) {
  const Naming& naming = options.naming;
  if (t.best_effort) {
    for (const int c : t.usable) {
      result.contacts[c].disagreement_mm = (t.estimates[c].tool_t_sensor_mm - t.tool_t_sensor_mm).norm();
      result.contacts[c].disagreement_sigma = result.contacts[c].disagreement_mm / t.estimates[c].sigma_mm;
    }
    const ContactConsensus& consensus = t.consensus;
    const std::size_t usable = t.usable.size();
    const std::string what =
        consensus.largest_agreeing >= 2
            ? std::to_string(consensus.groups_of_that_size) + " groups of " +
                  std::to_string(consensus.largest_agreeing) +
                  " contacts agree within themselves but not with each other"
            : usable == 2 ? std::string("the 2 contacts disagree")
                          : "no two of the " + std::to_string(usable) + " contacts agree";
    const std::string message =
        what + " (within " + num(options.consensus_threshold_sigma, 1) +
        " sigma of their noise): the contacts cannot tell which of them are right. Re-touch the "
        "markers (or touch more) and check their base positions; or accept a best-effort answer "
        "(calibrate --best-effort; SolveOptions::accept_best_effort)." +
        disagreementTable(problem, naming, result.contacts);
    if (!options.accept_best_effort) {
      fail(result, Status::no_contact_consensus, message, Concerns{{}, {}, t.usable, {}, -1});
      return false;
    }
    warn(result, WarningKind::best_effort, "best effort: " + message, Concerns{{}, {}, t.usable, {}, -1});
  }
  result.best_effort = t.best_effort;
  result.translation_redundant = !t.best_effort && t.inliers.size() >= 2;
  if (t.inliers.size() == 1 && !t.best_effort) {
    // With no check either, nothing at all can show a wrong marker index or a bad touch.
    warn(result, WarningKind::single_contact,
        "the translation rests on one contact (" + contactName(problem, naming, t.inliers[0]) +
        "): it has no redundancy, a bad touch cannot be detected; touch at least 3 markers" +
        (problem.checks.empty() ? std::string("; with no check given it cannot be verified either: touch 2 or more "
                                              "markers as contacts, or add checks (touched markers never used to solve)")
                                : std::string()),
        Concerns{{}, {}, {t.inliers[0]}, {}, -1});
  }
  return true;
}

// ---- 7. joint refinement and covariance ---------------------------------------------------------

/// Refines R and t jointly (ours, with refine) and returns their covariance (nullopt for
/// Method::paper). Best effort: t is the disagreeing contacts' median with the final rotation,
/// its uncertainty their spread.
std::optional<Matrix6d> refineAndCovariance(const HandEyeProblem& problem, const ObservationIndex& index,
                                            const SolveOptions& options, double loss_threshold,
                                            const std::vector<char>& use, const NoiseModel& noise,
                                            Translation& t, Eigen::Matrix3d& tool_R_sensor, SolveResult& result) {
  if (options.method == Method::paper) return std::nullopt;
  RefineOptions refine_options;
  refine_options.loss = options.loss;
  refine_options.loss_threshold_sigma = loss_threshold;
  refine_options.max_iterations = options.max_iterations;
  refine_options.contacts_inform_rotation = options.contacts_inform_rotation;
  const std::vector<int> refine_contacts = t.best_effort ? std::vector<int>{} : t.inliers;
  std::optional<Matrix6d> covariance;
  if (options.refine) {
    const std::optional<Refinement> refined = refineHandEye(
        {problem, index, use, refine_contacts, tool_R_sensor, t.tool_t_sensor_mm, noise, refine_options});
    if (refined) {
      result.refined = true;
      tool_R_sensor = refined->tool_R_sensor;
      if (refined->translation_estimated) t.tool_t_sensor_mm = refined->tool_t_sensor_mm;
      covariance = refined->covariance;
      result.robot_correction_mm = refined->robot_correction_mm;
      if (!refined->converged) {
        warn(result, WarningKind::refinement_limit,
             "the joint refinement stopped at its iteration limit (" + std::to_string(options.max_iterations) + ")");
      }
    } else {
      warn(result, WarningKind::refinement_failed, "the joint refinement failed; the result is the closed-form one");
    }
  }
  if (!covariance) {
    covariance = handEyeCovariance(
        {problem, index, use, refine_contacts, tool_R_sensor, t.tool_t_sensor_mm, noise, refine_options});
  }
  if (t.best_effort) {
    const std::vector<ContactEstimate> again =
        estimateContactTranslations(problem, index, tool_R_sensor, t.position_weights, noise);
    std::vector<Eigen::Vector3d> points;
    for (const int c : t.usable) points.push_back(again[c].tool_t_sensor_mm);
    t.tool_t_sensor_mm = geometricMedian(points).value_or(t.tool_t_sensor_mm);
    if (covariance) {
      Eigen::Vector3d var = Eigen::Vector3d::Zero();
      for (const auto& p : points) var += (p - t.tool_t_sensor_mm).cwiseAbs2();
      var /= static_cast<double>(points.size() * std::max<std::size_t>(points.size() - 1, 1));
      covariance->block<3, 3>(3, 3) = var.asDiagonal();
    }
  }
  return covariance;
}

// ---- 8. residual tables, contacts, checks -------------------------------------------------------

/// Each contact's final estimate (4), its residual in base and (with consensus) its
/// disagreement with the final t.
void contactResiduals(const HandEyeProblem& problem, const ObservationIndex& index, const std::vector<char>& use,
                      const NoiseModel& noise, const Translation& t, SolveResult& result) {
  const Eigen::Matrix3d& tool_R_sensor = result.rotation;
  const Eigen::Vector3d& translation = result.translation_mm;
  const std::vector<ContactEstimate> final_estimates =
      estimateContactTranslations(problem, index, tool_R_sensor, t.position_weights, noise);
  for (std::size_t c = 0; c < result.contacts.size(); ++c) {
    ContactResult& row = result.contacts[c];
    if (!final_estimates[c].usable) continue;
    row.tool_t_sensor_mm = final_estimates[c].tool_t_sensor_mm;
    const BasePrediction p = predictBasePosition(problem, index, row.marker, tool_R_sensor, translation, use);
    row.residual_mm = p.base_mm - problem.contacts[c].base_mm;
    row.residual_norm_mm = row.residual_mm.norm();
    if (!t.best_effort) {
      // Disagreement with the final t: (4) errs from t by the residual, in tool axes.
      const Eigen::Vector3d diff = final_estimates[c].tool_t_sensor_mm - translation;
      row.disagreement_mm = diff.norm();
      row.disagreement_sigma = diff.norm() / final_estimates[c].sigma_mm;
    }
  }
}

/// One row per check: predicted against touched base position, the prediction's 1 sigma and the
/// error expected against a touch; checks whose marker is not seen are named and not evaluated.
void checkRows(const HandEyeProblem& problem, const ObservationIndex& index, const std::vector<char>& use,
               const NoiseModel& noise, const Naming& naming, const std::optional<Matrix6d>& covariance,
               int contacts_used, SolveResult& result) {
  // A marker's repeating bias shifts the check's own prediction and, through t, every check by
  // the mean bias of the contacts t rests on.
  const double bias_var = noise.marker_bias_sigma_mm * noise.marker_bias_sigma_mm *
                          (1.0 + 1.0 / static_cast<double>(std::max(contacts_used, 1)));
  const Eigen::Matrix3d& base_R_tool = problem.base_R_tool;
  const Eigen::Matrix3d& tool_R_sensor = result.rotation;
  const double ss = noise.sensor_sigma_mm, sr = noise.robot_sigma_mm;
  const auto predict = [&](int marker) -> std::optional<CheckPrediction> {
    const BasePrediction p =
        predictBasePosition(problem, index, marker, tool_R_sensor, result.translation_mm, use);
    if (p.captures == 0) return std::nullopt;
    // Prediction covariance: J Sigma J^T with J = [-B [R p]x, B], plus the marker's own noise.
    CheckPrediction out;
    out.base_mm = p.base_mm;
    out.captures = p.captures;
    out.covariance_mm2 =
        (ss * ss / p.weight_sum + sr * sr * p.robot_weight_sq + bias_var) * Eigen::Matrix3d::Identity();
    if (covariance) {
      Eigen::Matrix<double, 3, 6> j;
      j.leftCols<3>() = -base_R_tool * detail::skew(tool_R_sensor * p.sensor_mean_mm);
      j.rightCols<3>() = base_R_tool;
      out.covariance_mm2 += j * *covariance * j.transpose();
    }
    return out;
  };
  evaluateChecks(problem.checks, naming, noise.contact_sigma_mm, predict, result, problem.check_covariance_mm2);
}

// ---- 9. the checks' gate -------------------------------------------------------------------------

/// The checks against their predicted error (common/calibration.h's gate). False when the solve
/// stops here (checks_disagree).
bool gateTheChecks(const HandEyeProblem& problem, const SolveOptions& options, const NoiseModel& noise,
                   SolveResult& result) {
  // Without an uncertainty (Method::paper) there is no predicted error to test against.
  if (!result.uncertainty) return true;
  return gateCalibrationChecks(problem.checks, options, noise.contact_sigma_mm,
                               "check the contacts' marker indices and units, and that the board did not move; "
                               "`gantrycal inspect` shows every marker's index",
                               result);
}

// ---- the solve ----------------------------------------------------------------------------------

/// Steps 1-2: the checks of the input, enough data, the units and (with the plan) the moves
/// against the sensor. False when the run ends here (`result` says why, or `*rerun` what to do).
bool checkInput(const HandEyeProblem& problem, const ObservationIndex& index, const SolveOptions& options,
                const Plan& plan, SolveResult& result, std::optional<Rerun>* rerun) {
  const Naming& naming = options.naming;
  Concerns about;
  if (const std::string wrong = duplicateObservation(problem, index, naming, &about); !wrong.empty()) {
    fail(result, Status::invalid_input, wrong, about);
    return false;
  }
  // 1. enough data
  if (!checkEnoughData(problem, index, options, result)) return false;
  // 2. units
  result.units = checkUnits(problem, index, options.noise, options.units);
  if (!result.units.ok) {
    fail(result, Status::units_mismatch, result.units.message);
    return false;
  }
  if (result.units.verdict == UnitsVerdict::scale_warning) warn(result, WarningKind::units_scale, result.units.message);
  if (const std::string same = sharedRobotPosition(problem, index, naming, &about); !same.empty()) {
    fail(result, Status::inconsistent_moves, same, about);
    return false;
  }
  if (result.units.verdict == UnitsVerdict::one_capture_off && !plan.check_moves) {
    Concerns off;
    off.captures = {result.units.capture};
    fail(result, Status::inconsistent_moves,
         "the robot position of " + naming.ofCapture(result.units.capture) +
             " disagrees with what the sensor saw, the other captures agree with each other; check its robot position",
         off);
    return false;
  }
  // 2b. robot moves against the sensor, once on the data as given (not on its corrections)
  if (plan.check_moves) {
    *rerun = checkMoves(problem, index, options, result);
    if (*rerun || !result.moves.ok) return false;
  }
  return true;
}

/// Steps 6-9 on the rotation and the noise found: the translation, the refinement and the
/// covariance, the residual tables, the checks and their gate.
void solveTranslation(const HandEyeProblem& problem, const ObservationIndex& index, const SolveOptions& options,
                      double loss_threshold, const Eigen::Matrix3d& rotation,
                      const std::optional<Eigen::Matrix3d>& rotation_covariance, const std::vector<char>& use,
                      NoiseModel noise, SolveResult& result) {
  const Naming& naming = options.naming;
  // 6. translation
  Translation t;
  if (!estimateContacts(problem, index, naming, rotation, use, noise, result, &t)) return;
  chooseTranslation(problem, options, rotation, rotation_covariance, result, t);
  if (options.method != Method::paper && !t.best_effort && t.inliers.size() >= 3) {
    measureContactNoise(t, result, noise);
  }
  contactRows(t, options.consensus_threshold_sigma, result);
  if (!settleConsensus(problem, options, t, result)) return;
  // 7. joint refinement and covariance
  Eigen::Matrix3d tool_R_sensor = rotation;
  const std::optional<Matrix6d> covariance =
      refineAndCovariance(problem, index, options, loss_threshold, use, noise, t, tool_R_sensor, result);
  result.rotation = tool_R_sensor;
  result.translation_mm = t.tool_t_sensor_mm;
  // 7b. the head on the sensor's side of the board: a mirrored robot frame that moves in one
  // plane cannot show (handedness.h)
  result.handedness_from_moves = spansThreeDirections(problem, observedCaptures(problem));
  result.head_side = checkHeadSide(problem, use, tool_R_sensor, t.tool_t_sensor_mm, {}, naming);
  if (!result.head_side.ok) {
    fail(result, Status::mirrored_frame, result.head_side.message,
         Concerns{{result.head_side.capture}, {}, {}, {}, -1});
    return;
  }
  if (covariance) {
    result.uncertainty = uncertaintyOf(*covariance);
    fewDofWarnings(result);
  }
  // 8. residual tables, contacts, checks
  result.displacement = displacementResiduals(problem, index, tool_R_sensor, use);
  contactResiduals(problem, index, use, noise, t, result);
  checkRows(problem, index, use, noise, naming, covariance,
            t.best_effort ? static_cast<int>(t.usable.size()) : static_cast<int>(t.inliers.size()), result);
  // 9. the checks against their predicted error
  if (!gateTheChecks(problem, options, noise, result)) return;
  if (!result.handedness_from_moves && !result.head_side.decisive) {
    warn(result, WarningKind::handedness_unverified,
         "the moves lie in one plane, so they cannot show a robot axis that counts the other way (a Z counted "
         "downwards, an inverted axis), and " + headSideUndecided(result.head_side, naming) +
             "; the checks on the board's plane cannot show it either: add a capture moved along Z (e.g. 40 mm)");
  }
  result.status = Status::ok;
}

/// The core: the steps of hand_eye.h in order, once, on `problem`; each either fills its part
/// of the result, ends the solve with a status, or stops at a decision the driver carries out
/// (`rerun`). The plan says which decisions this run may still take.
CoreRun solveOnce(const HandEyeProblem& problem, const SolveOptions& options, const Plan& plan) {
  CoreRun run;
  SolveResult& result = run.result;
  result.method = options.method;
  Concerns about;
  if (const std::string wrong = validateData(problem, options.naming, &about); !wrong.empty()) {
    fail(result, Status::invalid_input, wrong, about);
    return run;
  }
  if (const std::string wrong = validateOptions(options); !wrong.empty()) {
    fail(result, Status::invalid_input, wrong);
    return run;
  }
  const ObservationIndex index = indexObservations(problem);
  if (!checkInput(problem, index, options, plan, result, &run.rerun)) return run;
  const double loss_threshold = options.loss_threshold_sigma > 0.0 ? options.loss_threshold_sigma
                                                                    : defaultLossThreshold(options.loss);
  // 3. rotation
  std::vector<char> use(problem.observations.size(), 1);  // observations not named outliers
  const std::optional<Eigen::Matrix3d> rotation =
      options.method == Method::paper ? detail::paperRotation(problem, index, options.naming, &result.warnings)
                                      : robustRotation(problem, index, options, loss_threshold, use, result);
  if (rotation) result.rotation = *rotation;
  // 3b. the sensor's scale
  if (rotation && plan.measure_scale) {
    bool carry_on = true;
    run.rerun = sensorScale(problem, index, options, *rotation, use, plan.compensate, result, &carry_on);
    if (run.rerun || !carry_on) return run;
  }
  // 4. noise and observability
  NoiseModel noise;
  std::optional<Eigen::Matrix3d> rotation_covariance;
  if (!checkObservability(problem, index, options, rotation, use, result, &noise, &rotation_covariance)) return run;
  // 5. gantry axes
  run.rerun = gantryAxes(problem, index, options, use, noise, plan.compensate, result);
  if (run.rerun) return run;
  solveTranslation(problem, index, options, loss_threshold, *rotation, rotation_covariance, use, noise, result);
  return run;
}

/// `problem` without the observations of capture `k` (its robot position stays: the indices hold).
HandEyeProblem withoutCapture(const HandEyeProblem& problem, int k) {
  HandEyeProblem rest = problem;
  rest.observations.clear();
  for (const MarkerObservation& o : problem.observations)
    if (o.capture != k) rest.observations.push_back(o);
  return rest;
}

/// What a decision established, added to the final result of the runs after it.
void applyDecision(const Rerun& d, const SolveOptions& options, SolveResult& final_result) {
  const Naming& naming = options.naming;
  std::vector<Warning>& warnings = final_result.warnings;
  switch (d.kind) {
    case Rerun::Kind::drop_capture: {
      final_result.moves = d.before.moves;
      final_result.dropped_captures.insert(final_result.dropped_captures.begin(), d.capture);
      // The capture has no observations now: not "unshared", but left out, said once.
      auto& unshared = final_result.unshared_captures;
      unshared.erase(std::remove(unshared.begin(), unshared.end(), d.capture), unshared.end());
      for (auto w = warnings.begin(); w != warnings.end();) {
        if (w->kind != WarningKind::capture_unshared) {
          ++w;
          continue;
        }
        auto& named = w->concerns.captures;
        named.erase(std::remove(named.begin(), named.end(), d.capture), named.end());
        if (named.empty()) {
          w = warnings.erase(w);
        } else {
          w->message = unsharedWarning(captureList(named, naming));
          ++w;
        }
      }
      warnings.insert(warnings.begin(), Warning{WarningKind::capture_left_out,
                                                naming.ofCapture(d.capture) +
                                                    " is left out, the others determine the rotation: " +
                                                    d.before.moves.message,
                                                Concerns{{d.capture}, {}, {}, {}, -1}});
      break;
    }
    case Rerun::Kind::correct_sensor: {
      final_result.units = d.before.units;  // as the data were given
      if (final_result.axes) {
        // The gantry's axes as the robot and the uncorrected sensor disagree (what compensate_axes would use).
        if (auto axes = estimateGantryAxes(d.uncorrected, indexObservations(d.uncorrected), d.use, options.noise,
                                           final_result.motion.required_move_mm)) {
          final_result.axes = axes;
        }
      }
      final_result.sensor_scale = d.scale;
      SensorCorrection& c = final_result.sensor_correction;
      c.applied = true;
      c.full = d.full;
      c.matrix = d.correction;
      c.sigma = d.full && d.scale.depth_axis_explains ? d.scale.depth_axis_sigma.maxCoeff() : d.scale.sigma;
      c.uncorrected_translation_shift_mm = d.shift_mm;
      warnings.insert(warnings.begin(), Warning{WarningKind::sensor_corrected, d.warning, {}});
      addScaleCovariance(d.uncorrected, d.scale, d.full, final_result);
      break;
    }
    case Rerun::Kind::compensate_axes:
      final_result.axes = d.before.axes;
      final_result.axes_compensated = true;
      warnings.insert(warnings.begin(), Warning{WarningKind::axes_compensated, d.compensated_warning, {}});
      break;
  }
}

}  // namespace

const char* methodName(Method method) {
  switch (method) {
    case Method::procrustes: return "procrustes";
    case Method::paper: return "paper";
  }
  return "unknown";
}

/// The driver: the core on the problem as given, then on each changed problem a run asks for (a
/// capture left out: the moves and the scale are checked again on the rest; the sensor's points
/// corrected, or the gantry's axes compensated: those decisions are not taken again), and what
/// each decision established added to the last run's result, the latest decision first.
SolveResult solveHandEye(const HandEyeProblem& problem, const SolveOptions& options) {
  const bool ours = options.method != Method::paper;
  Plan plan{ours, ours, true};
  HandEyeProblem current = problem;
  std::vector<Rerun> decisions;
  // Each capture is left out at most once and the other decisions are taken once: the loop ends
  // (and past that many decisions none is taken, whatever a run would ask).
  const std::size_t most = problem.robot_mm.size() + 2;
  for (;;) {
    if (decisions.size() >= most) plan = Plan{false, false, false};
    CoreRun run = solveOnce(current, options, plan);
    if (!run.rerun) {
      for (auto d = decisions.rbegin(); d != decisions.rend(); ++d) applyDecision(*d, options, run.result);
      return std::move(run.result);
    }
    Rerun& d = *run.rerun;
    switch (d.kind) {
      case Rerun::Kind::drop_capture:
        current = withoutCapture(current, d.capture);
        break;
      case Rerun::Kind::correct_sensor:
        current = correctSensorPoints(current, d.correction);
        plan.check_moves = plan.measure_scale = false;
        break;
      case Rerun::Kind::compensate_axes:
        current = compensateGantryAxes(current, *d.before.axes);
        plan = Plan{false, false, false};
        break;
    }
    decisions.push_back(std::move(d));
  }
}

}  // namespace gantrycal::calib
