#include "gantrycal/calib/hand_eye.h"

#include "gantrycal/calib/angles.h"

#include "model.h"
#include "paper_method.h"
#include "text.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <string>

namespace gantrycal::calib {
namespace {

constexpr int kMaxContacts = 64;

// The steps below call back into the whole solve (a capture dropped, the sensor's points
// corrected) and share the covariance's summary.
SolveResult solveCore(const HandEyeProblem& problem, const SolveOptions& options, bool allow_compensation,
                      bool allow_scale);
Uncertainty makeUncertainty(const Matrix6d& covariance);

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

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

/// The solve stops with `status`: the message, what it concerns, no translation, no uncertainty.
void fail(SolveResult& result, Status status, std::string message, Concerns concerns = {}) {
  result.status = status;
  result.message = std::move(message);
  result.concerns = std::move(concerns);
  result.uncertainty.reset();
  result.tool_t_sensor_mm.setZero();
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
  return {};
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
    result.warnings.push_back("no marker of " + lonely + " is seen in another capture: not used for the rotation");
  }
  if (options.method == Method::paper) {
    if (auto note = detail::paperCapturesWarning(problem, naming)) result.warnings.push_back(*note);
  }
  if (problem.contacts.empty()) {
    fail(result, Status::insufficient_data, "the translation needs at least one contact (a marker touched with the TCP)");
    return false;
  }
  return true;
}

// ---- 2b. robot moves against the sensor -------------------------------------------------------------

/// Every capture pair's move against what the sensor saw (move_consistency.h), in `result.moves`.
/// One capture off among enough others: the solve without it (returned, the capture named). Any
/// other disagreement: inconsistent_moves.
std::optional<SolveResult> checkMoves(const HandEyeProblem& problem, const ObservationIndex& index,
                                      const SolveOptions& options, bool allow_compensation, SolveResult& result) {
  const std::vector<char> all(problem.observations.size(), 1);
  result.moves = checkMoveConsistency(problem, index, all, options.noise, options.moves, options.naming);
  if (result.moves.ok) return std::nullopt;
  if (result.moves.off && result.moves.off_droppable) {
    const int k = *result.moves.off;
    HandEyeProblem rest = problem;
    rest.observations.clear();
    for (const MarkerObservation& o : problem.observations) {
      if (o.capture != k) rest.observations.push_back(o);
    }
    SolveResult solved = solveCore(rest, options, allow_compensation, true);
    solved.moves = result.moves;
    solved.dropped_captures.insert(solved.dropped_captures.begin(), k);
    // The capture has no observations now: not "unshared", but left out, said once.
    solved.unshared_captures.erase(std::remove(solved.unshared_captures.begin(), solved.unshared_captures.end(), k),
                                   solved.unshared_captures.end());
    solved.warnings.erase(std::remove_if(solved.warnings.begin(), solved.warnings.end(),
                                         [&](const std::string& w) {
                                           return w.rfind("no marker of " + options.naming.ofCapture(k) + " is seen", 0) == 0;
                                         }),
                          solved.warnings.end());
    solved.warnings.insert(solved.warnings.begin(),
                           options.naming.ofCapture(k) + " is left out, the others determine the rotation: " +
                               result.moves.message);
    return solved;
  }
  // The units' scale warning is the mistake's echo, not the sensor's scale.
  if (result.units.verdict == UnitsVerdict::scale_warning) {
    result.warnings.erase(std::remove(result.warnings.begin(), result.warnings.end(), result.units.message),
                          result.warnings.end());
  }
  Concerns about;
  if (result.moves.swapped) about.captures = {result.moves.swapped->first, result.moves.swapped->second};
  if (result.moves.off) about.captures = {*result.moves.off};
  fail(result, Status::inconsistent_moves, result.moves.message, about);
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
      result.warnings.push_back(std::string("the robust rotation fit (") + robustLossName(options.loss) +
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
    result.warnings.push_back("outliers left out of the rotation: " + names);
  }
  if (!fit->outlier_captures.empty()) {
    result.warnings.push_back("in " + captureList(fit->outlier_captures, naming) +
                              " at least half of the markers disagree with the other captures; check the "
                              "robot position and the cloud");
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
    const Eigen::Vector3d lateral = corrected.tool_R_sensor * Eigen::Vector3d(mean.x(), mean.y(), 0.0) *
                                    (s.depth_axis_sigma(0) / s.depth_axis_stretch(0));
    const Eigen::Vector3d depth = corrected.tool_R_sensor * Eigen::Vector3d(0.0, 0.0, mean.z()) *
                                  (s.depth_axis_sigma(1) / s.depth_axis_stretch(1));
    covariance.block<3, 3>(3, 3) += lateral * lateral.transpose() + depth * depth.transpose();
  } else {
    const Eigen::Vector3d dt = corrected.tool_R_sensor * mean * (s.sigma / s.sensor_vs_robot);
    covariance.block<3, 3>(3, 3) += dt * dt.transpose();
  }
  corrected.uncertainty = makeUncertainty(covariance);
}

/// The sensor's scale against the robot's moves (sensor_scale.h), measured for the rigid
/// rotation: recorded in `result`; beyond its noise, the solve on corrected sensor points
/// (returned), or with SensorScaleMode::fixed the failure (false in `*carry_on`).
std::optional<SolveResult> sensorScale(const HandEyeProblem& problem, const ObservationIndex& index,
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
                "compensate_axes puts it on the robot's side)"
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
  SolveResult corrected = solveCore(correctSensorPoints(problem, correction), options, allow_compensation, false);
  corrected.units = result.units;  // as the data were given
  if (corrected.axes) {
    // The gantry's axes as the robot and the uncorrected sensor disagree (what compensate_axes would use).
    NoiseModel axes_noise = options.noise;
    if (auto axes = estimateGantryAxes(problem, index, use, axes_noise, corrected.motion.required_move_mm)) {
      corrected.axes = axes;
    }
  }
  corrected.sensor_scale = s;
  corrected.sensor_corrected = true;
  corrected.sensor_correction_full = full;
  corrected.sensor_correction = correction;
  corrected.sensor_correction_sigma = full && s.depth_axis_explains ? s.depth_axis_sigma.maxCoeff() : s.sigma;
  corrected.uncorrected_translation_shift_mm = shift;
  // With 3 captures the uniform factor leaves the robot level 2 dof (sensor_scale.cpp, levels):
  // its sigma is the scale of a t(2) variable, which no finite allowance makes honest.
  const std::string few_dof =
      full || s.robot_dof >= 3 ? std::string()
      : s.robot_dof < 2        ? std::string("; its 1 sigma rests on the robot's prior alone and may be small: add a capture")
                               : "; its 1 sigma rests on the robot's noise from only " + std::to_string(s.robot_dof) +
                              " degrees of freedom (the scale takes 1 of 3 captures' 3) and may be small: add a capture";
  corrected.warnings.insert(corrected.warnings.begin(),
                            measured + "; corrected (sensor_correction in calibration.yaml); uncorrected the "
                                       "translation would move by " + num(shift, 2) +
                                " mm; have the sensor's calibration checked" + few_dof);
  addScaleCovariance(problem, s, full, corrected);
  return corrected;
}

// ---- 4. noise and observability -----------------------------------------------------------------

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
    fail(result, Status::degenerate_motion,
         result.motion.message.empty() ? std::string("the moves do not determine the rotation") : result.motion.message,
         about);
    if (!rotation) result.tool_R_sensor.setIdentity();
    return false;
  }
  if (result.units.verdict == UnitsVerdict::not_checked) {
    result.warnings.push_back("units not checked: the moves are too short to compare");
  }
  return true;
}

// ---- 5. gantry axes -----------------------------------------------------------------------------

/// The gantry's axes from >= 3 non-coplanar moves, in `result` and in a warning when notable.
/// With compensate_axes (and `allow_compensation`) returns the solve in the axes-corrected frame.
std::optional<SolveResult> gantryAxes(const HandEyeProblem& problem, const ObservationIndex& index,
                                      const SolveOptions& options, const std::vector<char>& use,
                                      const NoiseModel& noise, bool allow_compensation, SolveResult& result) {
  NoiseModel axes_noise = noise;
  axes_noise.robot_sigma_mm = options.noise.robot_sigma_mm;
  result.axes = estimateGantryAxes(problem, index, use, axes_noise, result.motion.required_move_mm);
  const bool compensate = options.compensate_axes && allow_compensation;
  if (!result.axes) {
    if (compensate) {
      result.warnings.push_back(
          "compensate_axes: the moves do not span three directions (add a move along Z); not compensated");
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
    result.warnings.push_back("gantry axes: scale error X, Y, Z " + vec(a.scale_error_ppm, 0) + " ppm (1 sigma " +
                              vec(a.scale_sigma_ppm, 0) + "), squareness XY, XZ, YZ " + vec(a.squareness_deg, 4) +
                              " deg (1 sigma " + vec(a.squareness_sigma_deg, 4) + "); compensate_axes corrects them");
  }
  if (!compensate) return std::nullopt;
  SolveResult compensated = solveCore(compensateGantryAxes(problem, a), options, false, false);
  compensated.axes = result.axes;
  compensated.axes_compensated = true;
  compensated.warnings.insert(compensated.warnings.begin(),
                              "solved in the axes-corrected base frame: robot positions, contacts "
                              "and checks mapped through true_from_commanded about " +
                                  options.naming.ofCapture(0));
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
      result.warnings.push_back(contactName(problem, naming, e.contact) + " is not seen in any capture and is not used");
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
      result.warnings.push_back(contactName(problem, options.naming, c) + " disagrees with the consensus of " +
                                std::to_string(t.inliers.size()) + " contacts by " +
                                num((t.estimates[c].tool_t_sensor_mm - t.tool_t_sensor_mm).norm()) +
                                " mm and is left out");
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
  double spread = 0.0, other = 0.0;
  for (const int c : t.inliers) {
    spread += (t.estimates[c].tool_t_sensor_mm - t.tool_t_sensor_mm).squaredNorm();
    other += t.estimates[c].sigma_mm * t.estimates[c].sigma_mm - noise.contact_sigma_mm * noise.contact_sigma_mm;
  }
  const int dof = 3 * (static_cast<int>(t.inliers.size()) - 1);
  const double n_in = static_cast<double>(t.inliers.size());
  // The prior tested against the measurement, as the robot's (noise.h): with 4 contacts nu = 9.
  result.noise.contact = noiseLevel(result.noise.contact.prior_mm, std::sqrt(std::max(0.0, spread / dof - other / n_in)),
                                    dof, 6);
  noise.contact_sigma_mm = result.noise.contact.used_mm;
}

/// A stated 1 sigma that rests on the robot's level measured from few degrees of freedom
/// against its prior (noise.h) is said, with what would measure it better. The touches' level
/// needs no such warning: it is measured only from 3 or more agreeing contacts, nu >= 6.
void fewDofWarnings(SolveResult& result) {
  const std::string robot = fewDofWarning(result.noise.robot, "the robot's noise",
                                          "add a capture (4 or more) or set solve.robot_sigma_mm to the robot's "
                                          "repeatability");
  if (!robot.empty()) result.warnings.push_back(robot);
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
        "markers (or touch more) and check their base positions; or accept a best-effort answer." +
        disagreementTable(problem, naming, result.contacts);
    if (!options.accept_best_effort) {
      fail(result, Status::no_contact_consensus, message, Concerns{{}, {}, t.usable, {}, -1});
      return false;
    }
    result.warnings.push_back("best effort: " + message);
  }
  result.best_effort = t.best_effort;
  result.translation_redundant = !t.best_effort && t.inliers.size() >= 2;
  if (t.inliers.size() == 1 && !t.best_effort) {
    // With no check either, nothing at all can show a wrong marker index or a bad touch.
    result.warnings.push_back(
        "the translation rests on one contact (" + contactName(problem, naming, t.inliers[0]) +
        "): it has no redundancy, a bad touch cannot be detected; touch at least 3 markers" +
        (problem.checks.empty() ? std::string("; with no check given it cannot be verified either: touch 2 or more "
                                              "markers as contacts, or add checks (touched markers never used to solve)")
                                : std::string()));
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
        result.warnings.push_back("the joint refinement stopped at its iteration limit (" +
                                  std::to_string(options.max_iterations) + ")");
      }
    } else {
      result.warnings.push_back("the joint refinement failed; the result is the closed-form one");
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

Uncertainty makeUncertainty(const Matrix6d& covariance) {
  Uncertainty u;
  u.covariance = covariance;
  u.rotation_deg = std::sqrt(std::max(0.0, covariance.topLeftCorner<3, 3>().trace())) * kDegPerRad;
  for (int i = 0; i < 3; ++i) {
    u.rotation_axis_deg(i) = std::sqrt(std::max(0.0, covariance(i, i))) * kDegPerRad;
    u.translation_mm(i) = std::sqrt(std::max(0.0, covariance(3 + i, 3 + i)));
  }
  return u;
}

// ---- 8. residual tables, contacts, checks -------------------------------------------------------

/// Each contact's final estimate (4), its residual in base and (with consensus) its
/// disagreement with the final t.
void contactResiduals(const HandEyeProblem& problem, const ObservationIndex& index, const std::vector<char>& use,
                      const NoiseModel& noise, const Translation& t, SolveResult& result) {
  const Eigen::Matrix3d& tool_R_sensor = result.tool_R_sensor;
  const Eigen::Vector3d& translation = result.tool_t_sensor_mm;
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
  const Eigen::Matrix3d& tool_R_sensor = result.tool_R_sensor;
  const double ss = noise.sensor_sigma_mm, sr = noise.robot_sigma_mm, sc = noise.contact_sigma_mm;
  int seen = 0;
  for (std::size_t c = 0; c < problem.checks.size(); ++c) {
    CheckResult row;
    row.check = static_cast<int>(c);
    row.marker = problem.checks[c].marker;
    row.measured_mm = problem.checks[c].base_mm;
    const BasePrediction p =
        predictBasePosition(problem, index, row.marker, tool_R_sensor, result.tool_t_sensor_mm, use);
    row.captures = p.captures;
    if (p.captures == 0) {
      result.warnings.push_back(naming.ofCheck(row.check) + " (" + naming.ofMarker(row.marker) +
                                ") is not seen in any capture and is not evaluated");
      result.checks.push_back(row);
      continue;
    }
    row.predicted_mm = p.base_mm;
    row.error_mm = p.base_mm - row.measured_mm;
    row.error_norm_mm = row.error_mm.norm();
    // Prediction covariance: J Sigma J^T with J = [-B [R p]x, B], plus the marker's own noise.
    Eigen::Matrix3d cov =
        (ss * ss / p.weight_sum + sr * sr * p.robot_weight_sq + bias_var) * Eigen::Matrix3d::Identity();
    if (covariance) {
      Eigen::Matrix<double, 3, 6> j;
      j.leftCols<3>() = -base_R_tool * detail::skew(tool_R_sensor * p.sensor_mean_mm);
      j.rightCols<3>() = base_R_tool;
      cov += j * *covariance * j.transpose();
    }
    row.predicted_sigma_mm = cov.diagonal().cwiseSqrt();
    row.expected_error_mm = std::sqrt(cov.trace() + 3.0 * sc * sc);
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

// ---- 9. the checks' gate -------------------------------------------------------------------------

/// The checks against their predicted error (check_gate.h). When they disagree: the status
/// checks_disagree naming the worst checks (the solution and every table kept for the report),
/// or with accept_check_failures a warning. False when the solve stops here.
bool gateTheChecks(const HandEyeProblem& problem, const SolveOptions& options, const NoiseModel& noise,
                   SolveResult& result) {
  // Without an uncertainty (Method::paper) there is no predicted error to test against.
  if (result.checks.empty() || !result.uncertainty) return true;
  CheckGateOptions gate_options;
  gate_options.contact_sigma_mm = noise.contact_sigma_mm;
  gate_options.total_probability = options.check_total_probability;
  gate_options.single_probability = options.check_single_probability;
  result.check_gate = gateChecks(result, gate_options);
  const CheckGate& gate = *result.check_gate;
  if (gate.pass()) return true;
  const Naming& naming = options.naming;
  const bool few = gate.verdict == CheckVerdict::few_checks_off;
  const std::vector<int>& named = few ? gate.off : gate.worst;
  std::string worst;
  const std::size_t shown = std::min<std::size_t>(named.size(), 3);
  for (std::size_t i = 0; i < shown; ++i) {
    const CheckResult& c = result.checks[static_cast<std::size_t>(named[i])];
    worst += (i ? ", " : "") + naming.ofCheck(c.check) + " (" + naming.ofMarker(problem.checks[c.check].marker) +
             ") " + num(c.error_norm_mm, c.error_norm_mm < 1.0 ? 3 : 1) + " mm off (expected " +
             num(c.expected_error_mm, 2) + " mm)";
  }
  const std::string message =
      few ? std::to_string(gate.off.size()) + " of " + std::to_string(gate.evaluated) +
                " checks disagree with the calibration far beyond their expected error while the others agree: " +
                worst + ". Those checks are wrong, not the calibration: a wrong marker index or a bad touch; check "
                "their [row, col] with `gantrycal inspect` and touch them again"
          : "the checks disagree with the calibration beyond their expected error (" +
                std::to_string(gate.evaluated) + " checks, mean " + num(result.check_mean_mm, 3) +
                " mm against an expected " + num(result.check_expected_mm, 3) + " mm): " + worst +
                ". The calibration is wrong: check the contacts' marker indices and units, and that the board did "
                "not move; `gantrycal inspect` shows every marker's index";
  if (options.accept_check_failures) {
    result.warnings.push_back(message + " (accepted: accept_check_failures)");
    return true;
  }
  result.status = Status::checks_disagree;
  result.message = message;
  result.concerns = Concerns{};
  result.concerns.checks = std::vector<int>(named.begin(), named.begin() + static_cast<std::ptrdiff_t>(shown));
  return false;
}

// ---- the solve ----------------------------------------------------------------------------------

/// The steps of hand_eye.h in order; each either fills its part of the result or ends the solve
/// with a status.
SolveResult solveCore(const HandEyeProblem& problem, const SolveOptions& options, bool allow_compensation,
                      bool allow_scale) {
  SolveResult result;
  result.method = options.method;
  const Naming& naming = options.naming;
  Concerns about;
  if (const std::string wrong = validateData(problem, naming, &about); !wrong.empty()) {
    fail(result, Status::invalid_input, wrong, about);
    return result;
  }
  if (const std::string wrong = validateOptions(options); !wrong.empty()) {
    fail(result, Status::invalid_input, wrong);
    return result;
  }
  const ObservationIndex index = indexObservations(problem);
  if (const std::string wrong = duplicateObservation(problem, index, naming, &about); !wrong.empty()) {
    fail(result, Status::invalid_input, wrong, about);
    return result;
  }
  const double loss_threshold = options.loss_threshold_sigma > 0.0 ? options.loss_threshold_sigma
                                                                    : defaultLossThreshold(options.loss);
  // 1. enough data
  if (!checkEnoughData(problem, index, options, result)) return result;
  // 2. units
  result.units = checkUnits(problem, index, options.noise, options.units);
  if (!result.units.ok) {
    fail(result, Status::units_mismatch, result.units.message);
    return result;
  }
  if (result.units.verdict == UnitsVerdict::scale_warning) result.warnings.push_back(result.units.message);
  // 2b. robot moves against the sensor, once on the data as given (not on its corrections)
  if (allow_scale && options.method != Method::paper) {
    if (auto dropped = checkMoves(problem, index, options, allow_compensation, result)) return *dropped;
    if (!result.moves.ok) return result;
  }
  // 3. rotation
  std::vector<char> use(problem.observations.size(), 1);  // observations not named outliers
  const std::optional<Eigen::Matrix3d> rotation =
      options.method == Method::paper ? detail::paperRotation(problem, index, naming, &result.warnings)
                                      : robustRotation(problem, index, options, loss_threshold, use, result);
  if (rotation) result.tool_R_sensor = *rotation;
  // 3b. the sensor's scale
  if (rotation && allow_scale && options.method != Method::paper) {
    bool carry_on = true;
    if (auto corrected = sensorScale(problem, index, options, *rotation, use, allow_compensation, result, &carry_on)) {
      return *corrected;
    }
    if (!carry_on) return result;
  }
  // 4. noise and observability
  NoiseModel noise;
  std::optional<Eigen::Matrix3d> rotation_covariance;
  if (!checkObservability(problem, index, options, rotation, use, result, &noise, &rotation_covariance)) {
    return result;
  }
  // 5. gantry axes
  if (auto compensated = gantryAxes(problem, index, options, use, noise, allow_compensation, result)) {
    return *compensated;
  }
  // 6. translation
  Translation t;
  if (!estimateContacts(problem, index, naming, *rotation, use, noise, result, &t)) return result;
  chooseTranslation(problem, options, *rotation, rotation_covariance, result, t);
  if (options.method != Method::paper && !t.best_effort && t.inliers.size() >= 3) {
    measureContactNoise(t, result, noise);
  }
  contactRows(t, options.consensus_threshold_sigma, result);
  if (!settleConsensus(problem, options, t, result)) return result;
  // 7. joint refinement and covariance
  Eigen::Matrix3d tool_R_sensor = *rotation;
  const std::optional<Matrix6d> covariance =
      refineAndCovariance(problem, index, options, loss_threshold, use, noise, t, tool_R_sensor, result);
  result.tool_R_sensor = tool_R_sensor;
  result.tool_t_sensor_mm = t.tool_t_sensor_mm;
  if (covariance) {
    result.uncertainty = makeUncertainty(*covariance);
    fewDofWarnings(result);
  }
  // 8. residual tables, contacts, checks
  result.displacement = displacementResiduals(problem, index, tool_R_sensor, use);
  contactResiduals(problem, index, use, noise, t, result);
  checkRows(problem, index, use, noise, naming, covariance,
            t.best_effort ? static_cast<int>(t.usable.size()) : static_cast<int>(t.inliers.size()), result);
  // 9. the checks against their predicted error
  if (!gateTheChecks(problem, options, noise, result)) return result;
  result.status = Status::ok;
  return result;
}

}  // namespace

const char* statusName(Status status) {
  switch (status) {
    case Status::ok: return "ok";
    case Status::invalid_input: return "invalid_input";
    case Status::insufficient_data: return "insufficient_data";
    case Status::units_mismatch: return "units_mismatch";
    case Status::degenerate_motion: return "degenerate_motion";
    case Status::no_contact_consensus: return "no_contact_consensus";
    case Status::sensor_scale_mismatch: return "sensor_scale_mismatch";
    case Status::checks_disagree: return "checks_disagree";
    case Status::inconsistent_moves: return "inconsistent_moves";
  }
  return "unknown";
}

const char* methodName(Method method) {
  switch (method) {
    case Method::procrustes: return "procrustes";
    case Method::paper: return "paper";
  }
  return "unknown";
}

Eigen::Isometry3d SolveResult::tool_T_sensor() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = tool_R_sensor;
  t.translation() = tool_t_sensor_mm;
  return t;
}

SolveResult solveHandEye(const HandEyeProblem& problem, const SolveOptions& options) {
  return solveCore(problem, options, true, true);
}

}  // namespace gantrycal::calib
