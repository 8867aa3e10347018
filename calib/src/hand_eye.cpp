#include "gantrycal/calib/hand_eye.h"
#include "gantrycal/calib/angles.h"

#include "model.h"
#include "text.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <string>

namespace gantrycal::calib {
namespace {

constexpr int kMaxContacts = 64;

using detail::num;
using detail::vec;

std::string contactName(const HandEyeProblem& problem, int c) {
  return "contact " + std::to_string(c) + " (marker " + std::to_string(problem.contacts[c].marker) + ")";
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

// Returns an empty string when the problem is well formed, otherwise what is wrong.
std::string validate(const HandEyeProblem& problem, const SolveOptions& options) {
  const int captures = static_cast<int>(problem.robot_mm.size());
  for (int k = 0; k < captures; ++k) {
    if (!finite(problem.robot_mm[k])) return "capture " + std::to_string(k) + ": robot position is not finite";
  }
  const Eigen::Matrix3d& b = problem.base_R_tool;
  if (!b.allFinite() || (b.transpose() * b - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      b.determinant() < 0.0) {
    return "base_R_tool is not a rotation";
  }
  for (std::size_t o = 0; o < problem.observations.size(); ++o) {
    const MarkerObservation& ob = problem.observations[o];
    const auto where = [&] {
      return "observation " + std::to_string(o) + " (capture " + std::to_string(ob.capture) + ", marker " +
             std::to_string(ob.marker) + ")";
    };
    if (ob.capture < 0 || ob.capture >= captures) {
      return where() + ": capture index out of range (" + std::to_string(captures) + " captures)";
    }
    if (!finite(ob.sensor_mm)) return where() + ": sensor position is not finite";
    if (!std::isfinite(ob.weight) || !(ob.weight > 0.0)) return where() + ": weight must be > 0";
  }
  for (std::size_t c = 0; c < problem.contacts.size(); ++c) {
    if (!finite(problem.contacts[c].base_mm)) return "contact " + std::to_string(c) + ": base position is not finite";
  }
  for (std::size_t c = 0; c < problem.checks.size(); ++c) {
    if (!finite(problem.checks[c].base_mm)) return "check " + std::to_string(c) + ": base position is not finite";
  }
  if (problem.contacts.size() > static_cast<std::size_t>(kMaxContacts)) {
    return "at most " + std::to_string(kMaxContacts) + " contacts (got " +
           std::to_string(problem.contacts.size()) + ")";
  }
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

// The published rotation (captures 0: reference, 1 and 2: the two moves), eq. in rotation.h.
std::optional<Eigen::Matrix3d> paperRotation(const HandEyeProblem& problem,
                                             const ObservationIndex& index, std::string* why) {
  const auto& obs = problem.observations;
  Eigen::Vector3d shift[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  int count[2] = {0, 0};
  for (const MarkerTrack& track : index.tracks) {
    const MarkerObservation* at[3] = {nullptr, nullptr, nullptr};
    for (int i = track.begin; i < track.end; ++i) {
      const MarkerObservation& o = obs[index.order[i]];
      if (o.capture <= 2) at[o.capture] = &o;
    }
    if (at[0] == nullptr) continue;
    for (int m = 0; m < 2; ++m) {
      if (at[m + 1] == nullptr) continue;
      shift[m] += at[m + 1]->sensor_mm - at[0]->sensor_mm;
      ++count[m];
    }
  }
  for (int m = 0; m < 2; ++m) {
    if (count[m] == 0) {
      *why = "method paper: no marker is seen in both capture 0 and capture " + std::to_string(m + 1);
      return std::nullopt;
    }
    shift[m] /= count[m];
  }
  const Eigen::Matrix3d tool_R_base = problem.base_R_tool.transpose();
  auto r = twoMoveRotation(tool_R_base * (problem.robot_mm[1] - problem.robot_mm[0]), shift[0],
                           tool_R_base * (problem.robot_mm[2] - problem.robot_mm[0]), shift[1]);
  if (!r) *why = "method paper: the moves of captures 1 and 2 from capture 0 are parallel or zero";
  return r;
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

std::string disagreementTable(const HandEyeProblem& problem, const std::vector<ContactResult>& rows) {
  std::string table;
  for (const ContactResult& row : rows) {
    if (row.captures == 0) continue;
    table += "\n  " + contactName(problem, row.contact) + ": " + num(row.disagreement_mm) +
             " mm from the median of the contacts, nearest other contact " + num(row.nearest_mm) +
             " mm, agrees with " + std::to_string(row.agrees_with);
  }
  return table;
}

SolveResult solveCore(const HandEyeProblem& problem, const SolveOptions& options, bool allow_compensation);

SolveResult fail(SolveResult result, Status status, std::string message) {
  result.status = status;
  result.message = std::move(message);
  result.uncertainty.reset();
  result.tool_t_sensor_mm.setZero();
  return result;
}

SolveResult solveCore(const HandEyeProblem& problem, const SolveOptions& options,
                      bool allow_compensation) {
  SolveResult result;
  result.method = options.method;
  const bool paper = options.method == Method::paper;
  const double loss_threshold = options.loss_threshold_sigma > 0.0 ? options.loss_threshold_sigma
                                                                    : defaultLossThreshold(options.loss);
  if (const std::string wrong = validate(problem, options); !wrong.empty()) {
    return fail(result, Status::invalid_input, wrong);
  }
  const auto& obs = problem.observations;
  const int n_obs = static_cast<int>(obs.size());
  const int captures = static_cast<int>(problem.robot_mm.size());
  const ObservationIndex index = indexObservations(problem);
  for (const MarkerTrack& track : index.tracks) {
    for (int i = track.begin + 1; i < track.end; ++i) {
      if (obs[index.order[i]].capture == obs[index.order[i - 1]].capture) {
        return fail(result, Status::invalid_input,
                    "marker " + std::to_string(track.marker) + " is observed twice in capture " +
                        std::to_string(obs[index.order[i]].capture));
      }
    }
  }

  // ---- 1. enough data -------------------------------------------------------------------------
  if (captures < 3) {
    return fail(result, Status::insufficient_data,
                "the rotation needs at least 3 captures (a reference and moves in 2 directions); got " +
                    std::to_string(captures));
  }
  std::vector<char> shares(captures, 0);
  for (const MarkerTrack& track : index.tracks) {
    if (track.size() < 2) continue;
    for (int i = track.begin; i < track.end; ++i) shares[obs[index.order[i]].capture] = 1;
  }
  std::string lonely;
  int sharing = 0;
  for (int k = 0; k < captures; ++k) {
    if (shares[k]) {
      ++sharing;
    } else {
      lonely += (lonely.empty() ? "" : ", ") + std::string("capture ") + std::to_string(k);
    }
  }
  if (sharing < 3) {
    return fail(result, Status::insufficient_data,
                "the rotation needs at least 3 captures that see common markers; " +
                    std::to_string(sharing) + " do" +
                    (lonely.empty() ? std::string() : " (no marker of " + lonely + " is seen in another capture)"));
  }
  if (!lonely.empty()) {
    result.warnings.push_back("no marker of " + lonely + " is seen in another capture: not used for the rotation");
  }
  if (paper && captures > 3) {
    result.warnings.push_back("method paper uses captures 0 (reference), 1 and 2 only for the rotation");
  }
  if (problem.contacts.empty()) {
    return fail(result, Status::insufficient_data,
                "the translation needs at least one contact (a marker touched with the TCP)");
  }

  // ---- 2. units -------------------------------------------------------------------------------
  result.units = checkUnits(problem, index, options.noise, options.units);
  if (!result.units.ok) return fail(result, Status::units_mismatch, result.units.message);
  if (result.units.verdict == UnitsVerdict::scale_warning) result.warnings.push_back(result.units.message);

  // ---- 3. rotation ----------------------------------------------------------------------------
  std::vector<char> use(n_obs, 1);  // observations not named outliers
  std::optional<Eigen::Matrix3d> rotation;
  const double prior_scale = std::hypot(options.noise.sensor_sigma_mm, options.noise.robot_sigma_mm);
  if (paper) {
    std::string why;
    rotation = paperRotation(problem, index, &why);
    if (!rotation) {
      // Parallel or zero moves: let the observability check below say which move to add.
      result.warnings.push_back(why);
    } else {
      const Eigen::Vector3d m1 = problem.robot_mm[1] - problem.robot_mm[0];
      const Eigen::Vector3d m2 = problem.robot_mm[2] - problem.robot_mm[0];
      const double angle = std::acos(std::clamp(m1.normalized().dot(m2.normalized()), -1.0, 1.0)) * kDegPerRad;
      if (std::abs(angle - 90.0) > 1.0) {
        result.warnings.push_back("method paper expects orthogonal moves; captures 1 and 2 move " +
                                  num(angle, 2) + " deg apart from capture 0");
      }
    }
  } else {
    RotationFitOptions fit_options;
    fit_options.loss = options.loss;
    fit_options.loss_threshold_sigma = loss_threshold;
    fit_options.outlier_threshold_sigma = options.outlier_threshold_sigma;
    fit_options.min_scale_mm = 0.5 * prior_scale;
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
    if (fit) {
      rotation = fit->tool_R_sensor;
      result.outlier_observations = fit->outliers;
      result.outlier_markers = fit->outlier_markers;
      result.outlier_captures = fit->outlier_captures;
      for (const ObservationOutlier& o : fit->outliers) use[o.observation] = 0;
      if (!fit->outliers.empty()) {
        std::string names;
        for (const ObservationOutlier& o : fit->outliers) {
          names += (names.empty() ? "" : ", ") + std::string("marker ") + std::to_string(o.marker) +
                   " in capture " + std::to_string(o.capture) + " (" + num(o.residual_mm) + " mm)";
        }
        result.warnings.push_back("outliers left out of the rotation: " + names);
      }
      if (!fit->outlier_captures.empty()) {
        std::string names;
        for (const int k : fit->outlier_captures) {
          names += (names.empty() ? "" : ", ") + std::string("capture ") + std::to_string(k);
        }
        result.warnings.push_back("in " + names + " at least half of the markers disagree with the other captures; check the robot position and the cloud");
      }
    }
  }
  // Without a rotation (moves in fewer than 2 directions) the noise is still measurable: any
  // rotation that aligns the one direction leaves the same residuals.
  Eigen::Matrix3d rotation_for_noise = Eigen::Matrix3d::Identity();
  if (rotation) {
    rotation_for_noise = *rotation;
  } else {
    std::vector<double> weights(n_obs);
    for (int o = 0; o < n_obs; ++o) weights[o] = obs[o].weight;
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(displacementCrossCovariance(problem, index, weights),
                                                Eigen::ComputeFullU | Eigen::ComputeFullV);
    if (svd.singularValues()(0) > 0.0) {
      Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
      d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
      rotation_for_noise = svd.matrixU() * d * svd.matrixV().transpose();
    }
  }
  if (rotation) result.tool_R_sensor = *rotation;

  // ---- 4. noise and observability ---------------------------------------------------------------
  result.noise = measureDisplacementNoise(problem, index, rotation_for_noise, use, options.noise);
  NoiseModel noise;
  noise.sensor_sigma_mm = result.noise.sensor.used_mm;
  noise.robot_sigma_mm = result.noise.robot.used_mm;
  noise.contact_sigma_mm = result.noise.contact.used_mm;
  const std::optional<Eigen::Matrix3d> rotation_covariance =
      rotation ? displacementRotationCovariance(problem, index, use, *rotation, noise) : std::nullopt;
  result.motion = analyzeMotion(problem, index, use, rotation_covariance, noise, options.motion);
  if (!result.motion.ok || !rotation) {
    SolveResult failed = fail(result, Status::degenerate_motion,
                              result.motion.message.empty()
                                  ? std::string("the moves do not determine the rotation")
                                  : result.motion.message);
    if (!rotation) failed.tool_R_sensor.setIdentity();
    return failed;
  }
  if (result.units.verdict == UnitsVerdict::not_checked) {
    result.warnings.push_back("units not checked: the moves are too short to compare");
  }

  // ---- 5. gantry axes -----------------------------------------------------------------------------
  NoiseModel axes_noise = noise;
  axes_noise.robot_sigma_mm = options.noise.robot_sigma_mm;
  result.axes = estimateGantryAxes(problem, index, use, axes_noise, result.motion.required_move_mm);
  if (result.axes) {
    const AxisDiagnostics& a = *result.axes;
    bool notable = false;
    for (int i = 0; i < 3; ++i) {
      notable |= std::abs(a.scale_error_ppm(i)) > std::max(3.0 * a.scale_sigma_ppm(i), 100.0);
      notable |= std::abs(a.squareness_deg(i)) > std::max(3.0 * a.squareness_sigma_deg(i), 0.005);
    }
    if (notable && !options.compensate_axes) {
      result.warnings.push_back(
          "gantry axes: scale error X, Y, Z " + vec(a.scale_error_ppm, 0) + " ppm (1 sigma " +
          vec(a.scale_sigma_ppm, 0) + "), squareness XY, XZ, YZ " + vec(a.squareness_deg, 4) +
          " deg (1 sigma " + vec(a.squareness_sigma_deg, 4) + "); compensate_axes corrects them");
    }
    if (options.compensate_axes && allow_compensation) {
      SolveResult compensated = solveCore(compensateGantryAxes(problem, a), options, false);
      compensated.axes = result.axes;
      compensated.axes_compensated = true;
      compensated.warnings.insert(compensated.warnings.begin(),
                                  "solved in the axes-corrected base frame: robot positions, contacts "
                                  "and checks mapped through true_from_commanded about capture 0");
      return compensated;
    }
  } else if (options.compensate_axes && allow_compensation) {
    result.warnings.push_back("compensate_axes: the moves do not span three directions (add a move along Z); not compensated");
  }

  // ---- 6. translation -----------------------------------------------------------------------------
  std::vector<double> position_weights(n_obs, 0.0);
  for (int o = 0; o < n_obs; ++o) position_weights[o] = use[o] ? obs[o].weight : 0.0;
  const std::vector<ContactEstimate> estimates =
      estimateContactTranslations(problem, index, *rotation, position_weights, noise);
  const int n_contacts = static_cast<int>(estimates.size());
  std::vector<int> usable;
  for (const ContactEstimate& e : estimates) {
    if (e.usable) {
      usable.push_back(e.contact);
    } else {
      result.warnings.push_back(contactName(problem, e.contact) + " is not seen in any capture and is not used");
    }
  }
  if (usable.empty()) {
    return fail(result, Status::insufficient_data,
                "no touched marker is seen in any capture: the translation needs at least one contact on a marker the sensor sees");
  }

  const ContactConsensus consensus = findContactConsensus(
      estimates, *rotation, rotation_covariance.value_or(Eigen::Matrix3d::Zero()),
      ConsensusOptions{options.consensus_threshold_sigma});
  result.contact_distance_mm = consensus.distance_mm;
  std::vector<int> inliers;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  bool best_effort = false;
  if (paper) {
    // The published estimate: (4) in the reference capture (or the first that sees the
    // marker), averaged over all contacts.
    for (const int c : usable) {
      const ContactEstimate& e = estimates[c];
      const auto it = std::find_if(e.per_capture.begin(), e.per_capture.end(),
                                   [](const CaptureTranslation& ct) { return ct.capture == 0; });
      translation += (it != e.per_capture.end() ? *it : e.per_capture.front()).tool_t_sensor_mm;
    }
    translation /= static_cast<double>(usable.size());
    inliers = usable;
  } else if (consensus.found) {
    inliers = consensus.inliers;
    translation = consensus.tool_t_sensor_mm;
    result.outlier_contacts = consensus.outliers;
    for (const int c : consensus.outliers) {
      result.warnings.push_back(contactName(problem, c) + " disagrees with the consensus of " +
                                std::to_string(inliers.size()) + " contacts by " +
                                num((estimates[c].tool_t_sensor_mm - translation).norm()) +
                                " mm and is left out");
    }
  } else {
    std::vector<Eigen::Vector3d> points;
    for (const int c : usable) points.push_back(estimates[c].tool_t_sensor_mm);
    translation = geometricMedian(points).value_or(combineContactTranslations(estimates, usable));
    best_effort = true;
  }

  // Contact noise measured from the spread of >= 3 agreeing contacts.
  if (!paper && !best_effort && inliers.size() >= 3) {
    double spread = 0.0, other = 0.0;
    for (const int c : inliers) {
      spread += (estimates[c].tool_t_sensor_mm - translation).squaredNorm();
      other += estimates[c].sigma_mm * estimates[c].sigma_mm - noise.contact_sigma_mm * noise.contact_sigma_mm;
    }
    const int dof = 3 * (static_cast<int>(inliers.size()) - 1);
    const double n_in = static_cast<double>(inliers.size());
    result.noise.contact.dof = dof;
    result.noise.contact.measured_mm = std::sqrt(std::max(0.0, spread / dof - other / n_in));
    if (dof >= 6) {
      result.noise.contact.used_mm = std::max(result.noise.contact.prior_mm, result.noise.contact.measured_mm);
      noise.contact_sigma_mm = result.noise.contact.used_mm;
    }
  }

  // Contact rows (before refinement: the contacts' own estimates and agreement).
  result.contacts.resize(n_contacts);
  for (int c = 0; c < n_contacts; ++c) {
    ContactResult& row = result.contacts[c];
    const ContactEstimate& e = estimates[c];
    row.contact = c;
    row.marker = e.marker;
    row.captures = static_cast<int>(e.per_capture.size());
    if (!e.usable) continue;
    row.tool_t_sensor_mm = e.tool_t_sensor_mm;
    row.nearest_mm = INFINITY;
    for (const int d : usable) {
      if (d == c) continue;
      row.nearest_mm = std::min(row.nearest_mm, consensus.distance_mm(c, d));
      if (consensus.distance_sigma(c, d) <= options.consensus_threshold_sigma) ++row.agrees_with;
    }
    if (!std::isfinite(row.nearest_mm)) row.nearest_mm = 0.0;
    row.inlier = std::find(inliers.begin(), inliers.end(), c) != inliers.end();
  }

  if (best_effort) {
    for (int c = 0; c < n_contacts; ++c) {
      if (!estimates[c].usable) continue;
      result.contacts[c].disagreement_mm = (estimates[c].tool_t_sensor_mm - translation).norm();
      result.contacts[c].disagreement_sigma = result.contacts[c].disagreement_mm / estimates[c].sigma_mm;
    }
    const std::string what =
        consensus.largest_agreeing >= 2
            ? std::to_string(consensus.groups_of_that_size) + " groups of " +
                  std::to_string(consensus.largest_agreeing) +
                  " contacts agree within themselves but not with each other"
            : usable.size() == 2 ? std::string("the 2 contacts disagree")
                                 : "no two of the " + std::to_string(usable.size()) + " contacts agree";
    const std::string message =
        what + " (within " + num(options.consensus_threshold_sigma, 1) +
        " sigma of their noise): the contacts cannot tell which of them are right. Re-touch the "
        "markers (or touch more) and check their base positions; or accept a best-effort answer." +
        disagreementTable(problem, result.contacts);
    if (!options.accept_best_effort) {
      return fail(result, Status::no_contact_consensus, message);
    }
    result.warnings.push_back("best effort: " + message);
  }
  result.best_effort = best_effort;
  result.translation_redundant = !best_effort && inliers.size() >= 2;
  if (inliers.size() == 1 && !best_effort) {
    result.warnings.push_back("the translation rests on one contact (" + contactName(problem, inliers[0]) +
                              "): it has no redundancy, a bad touch cannot be detected; touch at least 3 markers");
  }

  // ---- 7. joint refinement and covariance ---------------------------------------------------------
  Eigen::Matrix3d tool_R_sensor = *rotation;
  RefineOptions refine_options;
  refine_options.loss = options.loss;
  refine_options.loss_threshold_sigma = loss_threshold;
  refine_options.max_iterations = options.max_iterations;
  refine_options.contacts_inform_rotation = options.contacts_inform_rotation;
  const std::vector<int> refine_contacts = best_effort ? std::vector<int>{} : inliers;
  std::optional<Matrix6d> covariance;
  if (!paper && options.refine) {
    const std::optional<Refinement> refined =
        refineHandEye(problem, index, use, refine_contacts, tool_R_sensor, translation, noise, refine_options);
    if (refined) {
      result.refined = true;
      tool_R_sensor = refined->tool_R_sensor;
      if (refined->translation_estimated) translation = refined->tool_t_sensor_mm;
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
  if (!paper && !covariance) {
    covariance = handEyeCovariance(problem, index, use, refine_contacts, tool_R_sensor, translation, noise,
                                   refine_options);
  }
  if (best_effort) {
    // t from the disagreeing contacts: their median with the final rotation, its uncertainty
    // their spread.
    const std::vector<ContactEstimate> again =
        estimateContactTranslations(problem, index, tool_R_sensor, position_weights, noise);
    std::vector<Eigen::Vector3d> points;
    for (const int c : usable) points.push_back(again[c].tool_t_sensor_mm);
    translation = geometricMedian(points).value_or(translation);
    if (covariance) {
      Eigen::Vector3d var = Eigen::Vector3d::Zero();
      for (const auto& p : points) var += (p - translation).cwiseAbs2();
      var /= static_cast<double>(points.size() * std::max<std::size_t>(points.size() - 1, 1));
      covariance->block<3, 3>(3, 3) = var.asDiagonal();
    }
  }
  result.tool_R_sensor = tool_R_sensor;
  result.tool_t_sensor_mm = translation;
  if (covariance) result.uncertainty = makeUncertainty(*covariance);

  // ---- 8. residual tables ---------------------------------------------------------------------------
  result.displacement = displacementResiduals(problem, index, tool_R_sensor, use);
  const Eigen::Matrix3d& base_R_tool = problem.base_R_tool;
  const std::vector<ContactEstimate> final_estimates =
      estimateContactTranslations(problem, index, tool_R_sensor, position_weights, noise);
  for (int c = 0; c < n_contacts; ++c) {
    ContactResult& row = result.contacts[c];
    if (!final_estimates[c].usable) continue;
    row.tool_t_sensor_mm = final_estimates[c].tool_t_sensor_mm;
    const BasePrediction p = predictBasePosition(problem, index, row.marker, tool_R_sensor, translation, use);
    row.residual_mm = p.base_mm - problem.contacts[c].base_mm;
    row.residual_norm_mm = row.residual_mm.norm();
    if (!best_effort) {
      // Disagreement with the final t: (4) errs from t by the residual, in tool axes.
      const Eigen::Vector3d diff = final_estimates[c].tool_t_sensor_mm - translation;
      row.disagreement_mm = diff.norm();
      row.disagreement_sigma = diff.norm() / final_estimates[c].sigma_mm;
    }
  }

  const double ss = noise.sensor_sigma_mm, sr = noise.robot_sigma_mm, sc = noise.contact_sigma_mm;
  int seen = 0;
  for (std::size_t c = 0; c < problem.checks.size(); ++c) {
    CheckResult row;
    row.check = static_cast<int>(c);
    row.marker = problem.checks[c].marker;
    row.measured_mm = problem.checks[c].base_mm;
    const BasePrediction p = predictBasePosition(problem, index, row.marker, tool_R_sensor, translation, use);
    row.captures = p.captures;
    if (p.captures == 0) {
      result.warnings.push_back("check " + std::to_string(c) + " (marker " + std::to_string(row.marker) +
                                ") is not seen in any capture and is not evaluated");
      result.checks.push_back(row);
      continue;
    }
    row.predicted_mm = p.base_mm;
    row.error_mm = p.base_mm - row.measured_mm;
    row.error_norm_mm = row.error_mm.norm();
    // Prediction covariance: J Sigma J^T with J = [-B [R p]x, B], plus the marker's own noise.
    Eigen::Matrix3d cov = (ss * ss / p.weight_sum + sr * sr * p.robot_weight_sq) * Eigen::Matrix3d::Identity();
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
  return solveCore(problem, options, true);
}

}  // namespace gantrycal::calib
