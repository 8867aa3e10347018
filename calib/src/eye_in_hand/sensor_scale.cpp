#include "gantrycal/calib/eye_in_hand/sensor_scale.h"
#include "gantrycal/calib/eye_in_hand/displacement_noise.h"

#include "gantrycal/calib/eye_in_hand/rotation.h"
#include "common/procrustes.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <utility>
#include <vector>

namespace gantrycal::calib {

const char* sensorScaleModeName(SensorScaleMode mode) {
  switch (mode) {
    case SensorScaleMode::automatic: return "auto";
    case SensorScaleMode::uniform: return "uniform";
    case SensorScaleMode::fixed: return "fixed";
  }
  return "unknown";
}

std::optional<SensorScaleMode> parseSensorScaleMode(const char* text) {
  for (const SensorScaleMode m : {SensorScaleMode::automatic, SensorScaleMode::uniform, SensorScaleMode::fixed}) {
    if (std::strcmp(text, sensorScaleModeName(m)) == 0) return m;
  }
  return std::nullopt;
}

Eigen::Matrix3d SensorScale::correction(bool use_full) const {
  if (use_full && full_measured && depth_axis_measured && depth_axis_explains) {
    return Eigen::Vector3d(1.0 / depth_axis_stretch(0), 1.0 / depth_axis_stretch(0), 1.0 / depth_axis_stretch(1))
        .asDiagonal();
  }
  if (use_full && full_measured) return stretch.inverse();
  return Eigen::Matrix3d::Identity() / sensor_vs_robot;
}

namespace {

/// The centred pairs (a_o, b_o) of (3) with their weights and captures.
struct Centred {
  std::vector<Eigen::Vector3d> a, b;  ///< sensor side, robot side (tool frame)
  std::vector<double> w;
  std::vector<int> capture;
};

Centred centre(const HandEyeProblem& problem, const ObservationIndex& index, const std::vector<double>& weights) {
  Centred c;
  const auto& obs = problem.observations;
  const Eigen::Matrix3d tool_R_base = problem.base_R_tool.transpose();
  for (const MarkerTrack& track : index.tracks) {
    if (track.size() < 2) continue;
    double w_sum = 0.0;
    Eigen::Vector3d p_mean = Eigen::Vector3d::Zero(), r_mean = Eigen::Vector3d::Zero();
    int used = 0;
    for (int i = track.begin; i < track.end; ++i) {
      const int o = index.order[i];
      if (!(weights[o] > 0.0)) continue;
      ++used;
      w_sum += weights[o];
      p_mean += weights[o] * obs[o].sensor_mm;
      r_mean += weights[o] * problem.robot_mm[obs[o].capture];
    }
    if (used < 2) continue;
    p_mean /= w_sum;
    r_mean /= w_sum;
    for (int i = track.begin; i < track.end; ++i) {
      const int o = index.order[i];
      if (!(weights[o] > 0.0)) continue;
      c.a.push_back(obs[o].sensor_mm - p_mean);
      c.b.push_back(-tool_R_base * (problem.robot_mm[obs[o].capture] - r_mean));
      c.w.push_back(weights[o]);
      c.capture.push_back(obs[o].capture);
    }
  }
  return c;
}

/// (7) for the component P a_o of a_o (P a projector; all of it when `projector` is empty):
/// the 1 sigma of the factor c that maps that part of the sensor side onto the robot side.
double factorSigma(const Centred& c, int captures, double factor, double sensor_sigma, double robot_sigma,
                   const Eigen::Matrix3d* projector) {
  double d = 0.0;
  std::vector<Eigen::Vector3d> per_capture(static_cast<std::size_t>(captures), Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < c.a.size(); ++i) {
    const Eigen::Vector3d a = projector ? Eigen::Vector3d(*projector * c.a[i]) : c.a[i];
    d += c.w[i] * a.squaredNorm();
    per_capture[static_cast<std::size_t>(c.capture[i])] += c.w[i] * a;
  }
  if (!(d > 0.0)) return INFINITY;
  double robot = 0.0;
  for (const Eigen::Vector3d& s : per_capture) robot += s.squaredNorm();
  return std::sqrt(factor * factor * sensor_sigma * sensor_sigma * d + robot_sigma * robot_sigma * robot) / d;
}

/// The depth-axis model of (5): C = diag(l, l, z) in the sensor frame (a lateral factor and one
/// along the optical axis, the error a structured-light sensor's depth calibration makes), with
/// its rotation, by alternating least squares: R from the Procrustes problem of b_o against
/// C a_o [Arun, Huang, Blostein, IEEE TPAMI 9(5), 1987], then (l, z) linear for R:
///   l = sum w (q_x a_x + q_y a_y) / sum w (a_x^2 + a_y^2),  z = sum w q_z a_z / sum w a_z^2,
/// q_o = R^T b_o. Starts at the uniform factor and the rigid rotation.
struct DepthAxisFit {
  bool ok = false;
  double lateral = 1.0, depth = 1.0;  ///< the correction's factors
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
};

DepthAxisFit fitDepthAxis(const Centred& c, const Eigen::Matrix3d& start_rotation, double start_factor) {
  DepthAxisFit f;
  f.rotation = start_rotation;
  f.lateral = f.depth = start_factor;
  for (int iteration = 0; iteration < 20; ++iteration) {
    const Eigen::Vector3d d(f.lateral, f.lateral, f.depth);
    Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < c.a.size(); ++i) h += c.w[i] * c.b[i] * d.cwiseProduct(c.a[i]).transpose();
    f.rotation = detail::procrustes(h).rotation;
    double nl = 0.0, dl = 0.0, nz = 0.0, dz = 0.0;
    for (std::size_t i = 0; i < c.a.size(); ++i) {
      const Eigen::Vector3d q = f.rotation.transpose() * c.b[i];
      nl += c.w[i] * (q.x() * c.a[i].x() + q.y() * c.a[i].y());
      dl += c.w[i] * (c.a[i].x() * c.a[i].x() + c.a[i].y() * c.a[i].y());
      nz += c.w[i] * q.z() * c.a[i].z();
      dz += c.w[i] * c.a[i].z() * c.a[i].z();
    }
    if (!(dl > 0.0) || !(dz > 0.0)) return f;
    const double lateral = nl / dl, depth = nz / dz;
    const bool settled = std::abs(lateral - f.lateral) < 1e-12 && std::abs(depth - f.depth) < 1e-12;
    f.lateral = lateral;
    f.depth = depth;
    if (settled) break;
  }
  f.ok = f.lateral > 0.0 && f.depth > 0.0 && std::isfinite(f.lateral) && std::isfinite(f.depth);
  return f;
}

/// The correction C and rotation R of the full stretch, G = H A^-1 = R C (polar decomposition),
/// when the moves span 3 directions (A = sum w a a^T well conditioned); nullopt otherwise.
std::optional<std::pair<Eigen::Matrix3d, Eigen::Matrix3d>> polarStretch(const Eigen::Matrix3d& a_cov,
                                                                        const Eigen::Matrix3d& h) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> spread(a_cov);
  if (spread.info() != Eigen::Success || !(spread.eigenvalues()(0) > 1e-6 * spread.eigenvalues()(2))) return std::nullopt;
  const Eigen::Matrix3d g = h * a_cov.inverse();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(g, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d u_vt = svd.matrixU() * svd.matrixV().transpose();
  if (!(u_vt.determinant() > 0.0) || !(svd.singularValues()(2) > 0.0)) return std::nullopt;
  return std::make_pair(Eigen::Matrix3d(svd.matrixV() * svd.singularValues().asDiagonal() * svd.matrixV().transpose()),
                        u_vt);
}

/// What the models' noise is measured on: the problem, the observations in use, the prior.
struct ScaleData {
  const HandEyeProblem& problem;
  const ObservationIndex& index;
  const NoiseModel& prior;
  const Centred& c;
  std::vector<char> use;
  int captures = 0;

  // The noise of (7), measured on the data corrected by the model under test (a scale left in
  // would read as noise). Each model's parameters take their degrees of freedom from the robot
  // level, as the per-capture errors they absorb are the robot's: the uniform factor 1, the
  // depth-axis model 2, the full stretch 6 -- which 3 moves determine exactly, leaving nothing to
  // measure its noise with (it is then not tested). The robot level is chosen as noise.h chooses
  // it (noiseLevel): from nu >= 3 dof the prior tested against it by chi-square(nu), rejected ->
  // s sqrt(nu / (nu - 2)), else max(prior, s). 3 captures leave the uniform factor nu = 2 (3 robot
  // dof, 1 its own): its allowance would be infinite (a t(2) has no variance), so max(prior, s)
  // without one, and the test (scale - 1) / sigma is at worst a t(2) variable: P(|t_2| > 5) =
  // 1 - 5 / sqrt(27) = 3.8 % false alarms on an exact sensor when the prior is low. Resting on
  // the prior alone there (as before) made it N(0,1) times prior / sigma: at 4x, 21 %.
  // Returns whether the model is tested (robot dof >= 3 left).
  bool levels(const Eigen::Matrix3d& correction, const Eigen::Matrix3d& rotation, int parameters, double* sensor_mm,
              double* robot_mm, int* robot_dof) const {
    const NoiseReport level = measureDisplacementNoise(correctSensorPoints(problem, correction), index, rotation, use, prior);
    *sensor_mm = level.sensor.used_mm;
    const int dof = level.robot.dof - parameters;
    *robot_mm = prior.robot_sigma_mm;
    if (dof < 2) return false;
    if (robot_dof) *robot_dof = dof;
    // measureDisplacementNoise divided by all the robot's dof; the model took `parameters` of them.
    const double measured = level.robot.measured_mm * std::sqrt(static_cast<double>(level.robot.dof) / dof);
    *robot_mm = noiseLevel(prior.robot_sigma_mm, measured, dof, 2).used_mm;
    return dof >= 3;
  }
};

/// The full stretch's principal factors, their 1 sigma and whether they differ (`s.anisotropic`);
/// false when its symmetric part is not positive (s.stretch left the identity).
bool measureFullStretch(const ScaleData& data, const Eigen::Matrix3d& correction, const Eigen::Matrix3d& rotation,
                        const SensorScaleOptions& options, SensorScale& s) {
  s.stretch = correction.inverse();
  s.stretch = 0.5 * (s.stretch + s.stretch.transpose()).eval();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> principal(s.stretch);
  if (principal.info() != Eigen::Success || !(principal.eigenvalues()(0) > 0.0)) {
    s.stretch.setIdentity();
    return false;
  }
  s.full_measured = true;
  s.principal = principal.eigenvalues();
  s.principal_axes = principal.eigenvectors();
  double sensor_mm = 0.0, robot_mm = 0.0;
  s.full_tested = data.levels(correction, rotation, 6, &sensor_mm, &robot_mm, nullptr);
  const double mean = s.principal.mean();
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d u = s.principal_axes.col(i);
    const Eigen::Matrix3d along_u = u * u.transpose();
    const double f = 1.0 / s.principal(i);
    s.principal_sigma(i) = factorSigma(data.c, data.captures, f, sensor_mm, robot_mm, &along_u) / (f * f);
    const double aniso = std::abs(s.principal(i) - mean);
    s.anisotropic |=
        s.full_tested && aniso > options.significance_sigma * s.principal_sigma(i) && aniso > options.min_anisotropy;
  }
  return true;
}

/// The depth-axis model: 2 parameters where the full stretch has 6, so the same moves measure
/// it with less noise. It stands in for the full stretch when the full one does not differ from
/// it beyond noise along any of its principal directions (`s.depth_axis_explains`).
void measureDepthAxis(const ScaleData& data, const Eigen::Matrix3d& tool_R_sensor, double factor,
                      const SensorScaleOptions& options, SensorScale& s) {
  const DepthAxisFit fit = fitDepthAxis(data.c, tool_R_sensor, factor);
  if (!fit.ok) return;
  s.depth_axis_measured = true;
  s.depth_axis_stretch = Eigen::Vector2d(1.0 / fit.lateral, 1.0 / fit.depth);
  const Eigen::Matrix3d lateral_part = Eigen::Vector3d(1.0, 1.0, 0.0).asDiagonal();
  const Eigen::Matrix3d depth_part = Eigen::Vector3d(0.0, 0.0, 1.0).asDiagonal();
  double sensor_mm = 0.0, robot_mm = 0.0;
  const bool tested = data.levels(Eigen::Vector3d(fit.lateral, fit.lateral, fit.depth).asDiagonal(), fit.rotation, 2,
                                  &sensor_mm, &robot_mm, nullptr);
  s.depth_axis_sigma = Eigen::Vector2d(
      factorSigma(data.c, data.captures, fit.lateral, sensor_mm, robot_mm, &lateral_part) / (fit.lateral * fit.lateral),
      factorSigma(data.c, data.captures, fit.depth, sensor_mm, robot_mm, &depth_part) / (fit.depth * fit.depth));
  const Eigen::Matrix3d depth_stretch =
      Eigen::Vector3d(s.depth_axis_stretch(0), s.depth_axis_stretch(0), s.depth_axis_stretch(1)).asDiagonal();
  // Untested full stretch (too few moves): the depth-axis model is the only direction-dependent
  // one the data can test.
  bool explains = tested;
  for (int i = 0; i < 3 && s.full_tested; ++i) {
    const Eigen::Vector3d u = s.principal_axes.col(i);
    const double misfit = std::abs(s.principal(i) - u.dot(depth_stretch * u));
    explains &= misfit <= options.significance_sigma * s.principal_sigma(i) || misfit <= options.min_relative_error;
  }
  s.depth_axis_explains = explains;
  if (explains) {
    // Lateral against depth: one difference, measured with the two factors' noise.
    const double aniso = std::abs(s.depth_axis_stretch(0) - s.depth_axis_stretch(1));
    s.anisotropic = aniso > options.significance_sigma * s.depth_axis_sigma.norm() && aniso > options.min_anisotropy;
  }
}

}  // namespace

SensorScale estimateSensorScale(const HandEyeProblem& problem, const ObservationIndex& index,
                                const Eigen::Matrix3d& tool_R_sensor, const std::vector<double>& weights,
                                const NoiseModel& prior, const SensorScaleOptions& options) {
  SensorScale s;
  const Centred c = centre(problem, index, weights);
  double d = 0.0, n = 0.0;
  Eigen::Matrix3d a_cov = Eigen::Matrix3d::Zero(), h = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < c.a.size(); ++i) {
    d += c.w[i] * c.a[i].squaredNorm();
    n += c.w[i] * c.b[i].dot(tool_R_sensor * c.a[i]);
    a_cov += c.w[i] * c.a[i] * c.a[i].transpose();
    h += c.w[i] * c.b[i] * c.a[i].transpose();
  }
  if (!(d > 0.0) || !(n > 0.0) || !std::isfinite(n / d)) return s;
  const double factor = n / d;  // (6)
  s.measured = true;
  s.sensor_vs_robot = 1.0 / factor;
  s.observations = static_cast<int>(c.a.size());
  for (std::size_t i = 0; i < c.capture.size(); ++i) s.captures = std::max(s.captures, c.capture[i] + 1);

  ScaleData data{problem, index, prior, c, std::vector<char>(weights.size(), 0),
                 static_cast<int>(problem.robot_mm.size())};
  for (std::size_t o = 0; o < weights.size(); ++o) data.use[o] = weights[o] > 0.0 ? 1 : 0;

  // The uniform factor, tested against its own noise.
  data.levels(Eigen::Matrix3d::Identity() * factor, tool_R_sensor, 1, &s.sensor_sigma_mm, &s.robot_sigma_mm,
              &s.robot_dof);
  const double factor_sigma = factorSigma(c, data.captures, factor, s.sensor_sigma_mm, s.robot_sigma_mm, nullptr);
  s.sigma = factor_sigma / (factor * factor);
  const double off = std::abs(s.sensor_vs_robot - 1.0);
  s.significant = off > options.significance_sigma * s.sigma && off > options.min_relative_error;

  // The full stretch, then the depth-axis model that may stand in for it.
  const auto full = polarStretch(a_cov, h);
  if (!full || !measureFullStretch(data, full->first, full->second, options, s)) return s;
  measureDepthAxis(data, tool_R_sensor, factor, options, s);
  return s;
}

HandEyeProblem correctSensorPoints(const HandEyeProblem& problem, const Eigen::Matrix3d& correction) {
  HandEyeProblem corrected = problem;
  for (MarkerObservation& o : corrected.observations) o.sensor_mm = correction * o.sensor_mm;
  return corrected;
}

double uncorrectedTranslationShiftMm(const HandEyeProblem& problem, const Eigen::Matrix3d& tool_R_sensor,
                                     const Eigen::Matrix3d& correction) {
  if (problem.observations.empty()) return 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const MarkerObservation& o : problem.observations) mean += o.sensor_mm;
  mean /= static_cast<double>(problem.observations.size());
  return (tool_R_sensor * (correction - Eigen::Matrix3d::Identity()) * mean).norm();
}

}  // namespace gantrycal::calib
