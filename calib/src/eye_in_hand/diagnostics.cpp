#include "gantrycal/calib/eye_in_hand/diagnostics.h"
#include "gantrycal/calib/angles.h"
#include "gantrycal/calib/length_units.h"

#include "eye_in_hand/depth_shear.h"

#include "common/text.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>

#include <cmath>
#include <functional>
#include <limits>

namespace gantrycal::calib {
namespace {

// Calls fn(o, a, b) for each used observation o of a track with at least two: a its sensor
// position, b its robot position, both about the weighted means of the track's used observations.
template <typename Fn>
void forEachCentred(const HandEyeProblem& problem, const ObservationIndex& index, const MarkerTrack& track,
                    const std::vector<char>& use, Fn&& fn) {
  const auto& obs = problem.observations;
  double w_sum = 0.0;
  int count = 0;
  Eigen::Vector3d p_mean = Eigen::Vector3d::Zero(), r_mean = Eigen::Vector3d::Zero();
  for (int i = track.begin; i < track.end; ++i) {
    const int o = index.order[i];
    if (!use[o]) continue;
    w_sum += obs[o].weight;
    ++count;
    p_mean += obs[o].weight * obs[o].sensor_mm;
    r_mean += obs[o].weight * problem.robot_mm[obs[o].capture];
  }
  if (count < 2) return;
  p_mean /= w_sum;
  r_mean /= w_sum;
  for (int i = track.begin; i < track.end; ++i) {
    const int o = index.order[i];
    if (!use[o]) continue;
    const Eigen::Vector3d a = obs[o].sensor_mm - p_mean;
    const Eigen::Vector3d b = problem.robot_mm[obs[o].capture] - r_mean;
    fn(o, a, b);
  }
}

// Captures with at least one used observation of a marker that has another used observation.
std::vector<char> capturesInUse(const HandEyeProblem& problem, const ObservationIndex& index,
                                const std::vector<char>& use, double* mean_markers) {
  const auto& obs = problem.observations;
  std::vector<char> in_use(index.captures, 0);
  std::vector<int> count(index.captures, 0);
  for (const MarkerTrack& track : index.tracks) {
    int used = 0;
    for (int i = track.begin; i < track.end; ++i) used += use[index.order[i]] ? 1 : 0;
    if (used < 2) continue;
    for (int i = track.begin; i < track.end; ++i) {
      const int o = index.order[i];
      if (!use[o]) continue;
      in_use[obs[o].capture] = 1;
      ++count[obs[o].capture];
    }
  }
  if (mean_markers != nullptr) {
    double inv = 0.0;
    int n = 0;
    for (int k = 0; k < index.captures; ++k) {
      if (count[k] > 0) {
        inv += 1.0 / count[k];
        ++n;
      }
    }
    *mean_markers = n > 0 ? n / inv : 0.0;  // harmonic mean
  }
  return in_use;
}

struct Spread {
  Eigen::Matrix3d directions = Eigen::Matrix3d::Identity();
  Eigen::Vector3d extent = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  int count = 0;
  int first = -1;
};

// Principal directions and extents of the robot positions of the captures in use.
Spread robotSpread(const HandEyeProblem& problem, const std::vector<char>& in_use) {
  Spread s;
  for (std::size_t k = 0; k < in_use.size(); ++k) {
    if (!in_use[k]) continue;
    if (s.first < 0) s.first = static_cast<int>(k);
    s.mean += problem.robot_mm[k];
    ++s.count;
  }
  if (s.count == 0) return s;
  s.mean /= s.count;
  for (std::size_t k = 0; k < in_use.size(); ++k) {
    if (!in_use[k]) continue;
    const Eigen::Vector3d c = problem.robot_mm[k] - s.mean;
    s.scatter += c * c.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(s.scatter);
  for (int i = 0; i < 3; ++i) s.directions.col(i) = eig.eigenvectors().col(2 - i);
  for (int i = 0; i < 3; ++i) {
    double lo = INFINITY, hi = -INFINITY;
    for (std::size_t k = 0; k < in_use.size(); ++k) {
      if (!in_use[k]) continue;
      const double x = s.directions.col(i).dot(problem.robot_mm[k]);
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    s.extent(i) = hi - lo;
  }
  return s;
}

// The base axis (signed +) most aligned with (most = true) or most orthogonal to `v`.
Eigen::Vector3d baseAxis(const Eigen::Vector3d& v, bool most) {
  int best = 0;
  for (int i = 1; i < 3; ++i) {
    if (most ? std::abs(v(i)) > std::abs(v(best)) : std::abs(v(i)) < std::abs(v(best))) best = i;
  }
  return Eigen::Vector3d::Unit(best);
}

/// The foreign unit (centimetres, inches) the robot positions are in when the sensor saw the board
/// move `ratio` times as far as they say, within 3 % (a sensor's scale is off by 1-2 % at most);
/// metres have their own message (the clouds may be the ones in the wrong unit).
const ForeignLengthUnit* robotUnit(double ratio) {
  for (const ForeignLengthUnit& unit : kForeignLengthUnits) {
    if (unit.mm_per_unit < 100.0 && std::abs(ratio / unit.mm_per_unit - 1.0) < 0.03) return &unit;
  }
  return nullptr;
}

/// The one capture without which the others' scale `scale(k, &pairs)` is `within` tolerance, -1
/// when none or more than one.
int oneCaptureOff(int n, const std::function<double(int, int*)>& scale, const std::function<bool(double)>& within) {
  int alone = -1, agreeing = 0;
  for (int k = 0; k < n; ++k) {
    int pairs = 0;
    const double rest = scale(k, &pairs);
    if (pairs > 0 && std::isfinite(rest) && within(rest)) {
      alone = k;
      ++agreeing;
    }
  }
  return agreeing == 1 ? alone : -1;
}

}  // namespace

UnitsCheck checkUnits(const HandEyeProblem& problem, const ObservationIndex& index,
                      const NoiseModel& noise, const UnitsOptions& options) {
  const auto& obs = problem.observations;
  const int n = index.captures;
  // Mean |sensor displacement| of the markers shared by each pair of captures.
  std::vector<double> sum(static_cast<std::size_t>(n) * n, 0.0);
  std::vector<int> count(static_cast<std::size_t>(n) * n, 0);
  for (const MarkerTrack& track : index.tracks) {
    for (int i = track.begin; i < track.end; ++i) {
      const int a = index.order[i];
      for (int j = i + 1; j < track.end; ++j) {
        const int b = index.order[j];
        const std::size_t cell = static_cast<std::size_t>(obs[a].capture) * n + obs[b].capture;
        sum[cell] += (obs[b].sensor_mm - obs[a].sensor_mm).norm();
        ++count[cell];
      }
    }
  }
  double max_robot = 0.0, max_sensor = 0.0;
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      const std::size_t cell = static_cast<std::size_t>(a) * n + b;
      if (count[cell] == 0) continue;
      max_robot = std::max(max_robot, (problem.robot_mm[b] - problem.robot_mm[a]).norm());
      max_sensor = std::max(max_sensor, sum[cell] / count[cell]);
    }
  }
  UnitsCheck check;
  if (max_robot <= 10.0 * noise.robot_sigma_mm && max_sensor <= 10.0 * noise.sensor_sigma_mm) {
    return check;  // nothing moved measurably: the motion check reports it
  }
  if (max_robot <= 0.0) {
    check.ok = false;
    check.verdict = UnitsVerdict::mismatch;
    check.sensor_to_robot = INFINITY;
    check.message = "the sensor saw the board move by up to " + detail::num(max_sensor) +
                    " mm but all robot positions are the same: the robot positions do not "
                    "belong to the captures";
    return check;
  }
  // Least-squares scale over the pairs whose move is at least half the longest (of the pairs
  // left when capture `skip` is left out, -1: none).
  const auto scale = [&](int skip, int* pairs) {
    double longest = 0.0;
    for (int pass = 0; pass < 2; ++pass) {
      double sr = 0.0, rr = 0.0;
      if (pairs) *pairs = 0;
      for (int a = 0; a < n; ++a) {
        for (int b = a + 1; b < n; ++b) {
          const std::size_t cell = static_cast<std::size_t>(a) * n + b;
          if (count[cell] == 0 || a == skip || b == skip) continue;
          const double r = (problem.robot_mm[b] - problem.robot_mm[a]).norm();
          if (pass == 0) {
            longest = std::max(longest, r);
            continue;
          }
          if (r < 0.5 * longest) continue;
          sr += (sum[cell] / count[cell]) * r;
          rr += r * r;
          if (pairs) ++*pairs;
        }
      }
      if (pass == 1) return rr > 0.0 ? sr / rr : std::numeric_limits<double>::quiet_NaN();
    }
    return std::numeric_limits<double>::quiet_NaN();
  };
  const auto within = [&](double ratio) {
    return ratio <= 1.0 + options.tolerance && ratio >= 1.0 / (1.0 + options.tolerance);
  };
  const double ratio = scale(-1, &check.pairs_used);
  check.sensor_to_robot = ratio;
  // One robot position mistyped (3300 for 330) spoils every pair with its capture: the others
  // agree with each other. Named with its capture before any unit is blamed; the moves' check
  // (move_consistency.h) then says by how much it is off.
  if (!within(ratio) && n >= 3) {
    if (const int alone = oneCaptureOff(n, scale, within); alone >= 0) {
      check.verdict = UnitsVerdict::one_capture_off;
      check.capture = alone;
      check.sensor_to_robot = scale(alone, &check.pairs_used);
      return check;
    }
  }
  const double decades = std::log10(std::max(ratio, 1e-300));
  const std::string seen = "the sensor saw the board move " + detail::num(ratio, ratio < 0.01 ? 6 : 3) +
                           " times as far as the robot moved";
  if (std::abs(decades + 3.0) < 0.35) {
    check.ok = false;
    check.verdict = UnitsVerdict::cloud_in_metres;
    check.message = seen + ": the clouds look like metres; set the cloud units to m "
                           "(sensor.cloud_units: m) so that they are converted to mm";
  } else if (std::abs(decades - 3.0) < 0.35) {
    check.ok = false;
    check.verdict = UnitsVerdict::cloud_in_millimetres_or_robot_in_metres;
    check.message = seen + ": the clouds look like millimetres read as metres (set "
                           "sensor.cloud_units: mm), or the robot positions are in metres "
                           "(give them in mm)";
  } else if (const ForeignLengthUnit* unit = robotUnit(ratio)) {
    check.ok = false;
    check.verdict = UnitsVerdict::robot_in_foreign_units;
    check.message = seen + ": the robot positions look like " + unit->name + "; give them in mm (multiply every "
                    "captures[].robot by " + detail::num(unit->mm_per_unit, unit->mm_per_unit < 20 ? 0 : 1) + ")";
  } else if (!within(ratio)) {
    check.ok = false;
    check.verdict = UnitsVerdict::mismatch;
    check.message = seen + ": a rigidly mounted sensor sees the board move exactly as far as "
                           "the robot moved; check the units of the clouds and of the robot "
                           "positions, and that each robot position belongs to its capture";
  } else if (std::abs(ratio - 1.0) > options.warn_above) {
    check.verdict = UnitsVerdict::scale_warning;
    check.message = seen + " (" + detail::num((ratio - 1.0) * 100.0, 2) +
                    " %): the sensor's or the gantry's scale is off by that much";
  } else {
    check.verdict = UnitsVerdict::consistent;
  }
  return check;
}

namespace {

/// How long a suggested move can be and still be one a user can make (issue 26): within the view
/// the captures show (`in_view_mm`, 0: unknown) and within 5 times the travel they span (and
/// 500 mm); `limit` says which bounds it.
struct MoveReach {
  double mm = 0.0;
  std::string limit;
};
MoveReach moveReach(double in_view_mm, double extent_mm, const std::string& from) {
  const double travel = std::max(5.0 * extent_mm, 500.0);  // far beyond the moves made, and any board's view
  MoveReach r;
  r.mm = in_view_mm > 0.0 ? std::min(in_view_mm, travel) : travel;
  r.limit = in_view_mm > 0.0 && in_view_mm <= travel
                ? "the board stays in view for about " + detail::num(in_view_mm, 0) + " mm from " + from +
                      " (as far as the captures show the field of view)"
                : "that is over 5 times the travel the captures span (and over 500 mm)";
  return r;
}

/// An action only when it can work (issue 26): when the move analyzeMotion found is longer than
/// `reach`, rewrites `m` to ask for more captures within it instead -- the rotation's sigma falls
/// with the square root of their number (and with the extent, here the reach) -- and returns
/// true. Too-short moves scale the measured sigma; a missing direction needs
/// required_move / (reach sqrt(k)) below the limit.
bool suggestWithinView(MotionDiagnostics& m, int captures, double e1, double e2, const MoveReach& reach,
                       const std::string& noise_text, const std::string& sigma_text, const MotionOptions& options,
                       const Naming& naming) {
  if (!(m.suggested_move_mm > reach.mm)) return false;
  const std::string lower_noise = "or lower the noise (the sensor's exposure for the board, a closer board)";
  if (m.problem == MotionProblem::too_short) {
    if (!std::isfinite(m.rotation_sigma_deg)) return false;
    m.beyond_view = true;
    const double gain = m.rotation_sigma_deg / options.max_rotation_sigma_deg * e2 / std::max(reach.mm, e2);
    const int now = std::max(captures, 1);
    m.suggested_captures = std::max(1, static_cast<int>(std::ceil(now * gain * gain)) - now);
    m.message = "the robot moves are too short for the measured noise " + noise_text + ": they span " +
                detail::num(e1) + " mm and " + detail::num(e2) + " mm, which leaves the rotation " + sigma_text +
                " (limit " + detail::num(options.max_rotation_sigma_deg, 3) + " deg); a move of " +
                detail::num(m.suggested_move_mm, 0) + " mm would fix it, but " + reach.limit + ": add about " +
                std::to_string(m.suggested_captures) +
                " captures spread over the view along two directions (the rotation's sigma falls with the square "
                "root of their number), " + lower_noise;
    return true;
  }
  m.beyond_view = true;
  const double ratio = m.required_move_mm / std::max(reach.mm, 1e-9);
  m.suggested_captures =
      std::max(m.problem == MotionProblem::no_motion ? 2 : 1, static_cast<int>(std::ceil(ratio * ratio)));
  const std::string along = m.problem == MotionProblem::no_motion
                                ? "along " + naming.ofDirection(Eigen::Vector3d::UnitX()) + " and along " +
                                      naming.ofDirection(Eigen::Vector3d::UnitY())
                                : "along " + naming.ofDirection(m.suggested_direction);
  m.message = m.message.substr(0, m.message.find("; add ")) + "; a move of " + detail::num(m.suggested_move_mm, 0) +
              " mm " + along + " would fix it at this noise, but " + reach.limit + ": add about " +
              std::to_string(m.suggested_captures) + " captures moved up to " + detail::num(reach.mm, 0) + " mm " +
              along + " (the rotation's sigma falls with the square root of their number), " + lower_noise;
  return true;
}

}  // namespace

MotionDiagnostics analyzeMotion(const HandEyeProblem& problem, const ObservationIndex& index,
                                const std::vector<char>& use,
                                const std::optional<Eigen::Matrix3d>& rotation_covariance,
                                const NoiseModel& noise, const MotionOptions& options,
                                const Naming& naming) {
  MotionDiagnostics m;
  double markers = 0.0;
  const std::vector<char> in_use = capturesInUse(problem, index, use, &markers);
  const Spread spread = robotSpread(problem, in_use);
  m.captures_used = spread.count;
  m.directions = spread.directions;
  m.extent_mm = spread.extent;
  const double s = noise.sensor_sigma_mm, r = noise.robot_sigma_mm;
  // One move between two captures: both positions' robot error and their markers' mean error.
  m.move_noise_mm = std::sqrt(2.0 * (r * r + (markers > 0 ? s * s / markers : s * s)));
  const double limit_rad = options.max_rotation_sigma_deg / kDegPerRad;
  // A move of length L fixes its direction to about move_noise / L.
  m.required_move_mm = m.move_noise_mm / limit_rad;
  for (int i = 0; i < 3; ++i) m.rank += m.extent_mm(i) >= m.required_move_mm ? 1 : 0;
  m.condition = m.extent_mm(1) > 0.0 ? m.extent_mm(0) / m.extent_mm(1) : INFINITY;

  double sigma_rad = INFINITY;
  if (rotation_covariance) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(*rotation_covariance);
    sigma_rad = std::sqrt(std::max(0.0, eig.eigenvalues()(2)));
    m.weakest_rotation_axis = problem.base_R_tool * eig.eigenvectors().col(2);
  }
  m.rotation_sigma_deg = sigma_rad * kDegPerRad;
  m.ok = spread.count >= 2 && std::isfinite(sigma_rad) && sigma_rad <= limit_rad;
  if (m.ok) return m;

  const int from = std::max(spread.first, 0);
  m.suggested_from_capture = from;
  const double e1 = m.extent_mm(0), e2 = m.extent_mm(1);
  const std::string noise_text = "(measured noise: sensor " + detail::num(s, 4) + " mm, robot " +
                                 detail::num(r, 4) + " mm per axis)";
  const std::string sigma_text =
      std::isfinite(m.rotation_sigma_deg) ? "+-" + detail::num(m.rotation_sigma_deg, 3) + " deg"
                                          : "undetermined";
  const MoveReach reach = moveReach(options.max_move_in_view_mm, e1, naming.ofCapture(from));
  if (e1 < 3.0 * m.move_noise_mm) {
    m.problem = MotionProblem::no_motion;
    m.suggested_direction = Eigen::Vector3d::UnitX();
    m.suggested_move_mm = std::ceil(m.required_move_mm);
    m.message = "the robot did not move between the captures (largest distance " +
                detail::num(e1) + " mm) " + noise_text +
                ": the rotation needs moves in two directions; add captures moved at least " +
                detail::num(m.suggested_move_mm, 0) + " mm along " + naming.ofDirection(Eigen::Vector3d::UnitX()) +
                " and along " + naming.ofDirection(Eigen::Vector3d::UnitY()) + " from " +
                naming.ofCapture(from);
  } else if (e2 < std::max(3.0 * m.move_noise_mm, 0.02 * e1)) {
    m.problem = MotionProblem::collinear;
    const Eigen::Vector3d along = spread.directions.col(0);
    m.suggested_direction = baseAxis(along, false);
    m.suggested_move_mm = std::ceil(std::max(m.required_move_mm, e1));
    // As long as the moves made balances the two directions; within the view is enough when the
    // noise allows it there.
    if (m.suggested_move_mm > reach.mm && m.required_move_mm <= reach.mm) m.suggested_move_mm = std::floor(reach.mm);
    m.message = "the robot moves are collinear (all along " +
                naming.ofDirection(baseAxis(along, true)) + ", direction " + detail::vec(along, 3) +
                "; across it they span " + detail::num(e2) + " mm): fewer than 2 directions, " +
                "the rotation about that line is " + sigma_text +
                "; add a capture moved " + detail::num(m.suggested_move_mm, 0) + " mm along " +
                naming.ofDirection(m.suggested_direction) + " from " + naming.ofCapture(from);
  } else {
    m.problem = MotionProblem::too_short;
    const Eigen::Vector3d across = spread.directions.col(e1 < m.required_move_mm ? 0 : 1);
    m.suggested_direction = baseAxis(across, true);
    // The rotation error falls as 1 / L: scale the existing extent up to the limit.
    const double needed = std::isfinite(m.rotation_sigma_deg)
                              ? e2 * m.rotation_sigma_deg / options.max_rotation_sigma_deg
                              : m.required_move_mm;
    m.suggested_move_mm = std::ceil(std::max(needed, m.required_move_mm));
    m.message = "the robot moves are too short for the measured noise " + noise_text +
                ": they span " + detail::num(e1) + " mm and " + detail::num(e2) +
                " mm, which leaves the rotation " + sigma_text + " (limit " +
                detail::num(options.max_rotation_sigma_deg, 3) + " deg); add a capture moved " +
                detail::num(m.suggested_move_mm, 0) + " mm along " +
                naming.ofDirection(m.suggested_direction) + " from " + naming.ofCapture(from) +
                (e1 < m.required_move_mm ? " and one as long along a second axis" : "");
  }
  if (suggestWithinView(m, spread.count, e1, e2, reach, noise_text, sigma_text, options, naming)) return m;
  m.suggested_robot_mm = problem.robot_mm.empty()
                             ? Eigen::Vector3d::Zero()
                             : Eigen::Vector3d(problem.robot_mm[from] +
                                               m.suggested_move_mm * m.suggested_direction);
  m.message += " (" + naming.ofRobotPosition(m.suggested_robot_mm) + ")";
  return m;
}

std::optional<AxisDiagnostics> estimateGantryAxes(const HandEyeProblem& problem,
                                                  const ObservationIndex& index,
                                                  const std::vector<char>& use,
                                                  const NoiseModel& noise, double min_extent_mm) {
  double markers = 0.0;
  const std::vector<char> in_use = capturesInUse(problem, index, use, &markers);
  const Spread spread = robotSpread(problem, in_use);
  if (spread.count < 4 || !(spread.extent(2) >= min_extent_mm)) return std::nullopt;

  // Least squares for S in a_o = S b_o (a: sensor_p about its marker's mean, b: robot_k about
  // the same mean): S = (sum w a b^T) (sum w b b^T)^-1.
  const auto& obs = problem.observations;
  Eigen::Matrix3d ab = Eigen::Matrix3d::Zero(), bb = Eigen::Matrix3d::Zero();
  for (const MarkerTrack& track : index.tracks) {
    forEachCentred(problem, index, track, use, [&](int o, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      ab += obs[o].weight * a * b.transpose();
      bb += obs[o].weight * b * b.transpose();
    });
  }
  const Eigen::LDLT<Eigen::Matrix3d> bb_ldlt(bb);
  if (bb_ldlt.info() != Eigen::Success) return std::nullopt;
  const Eigen::Matrix3d s = bb_ldlt.solve(ab.transpose()).transpose();

  // -S = (B R)^T A = Q U: Q orthogonal, U upper triangular with a positive diagonal.
  const Eigen::Matrix3d m = -s;
  if (!(m.determinant() > 0.0)) return std::nullopt;  // mirrored axes: not a rigid sensor
  const Eigen::HouseholderQR<Eigen::Matrix3d> qr(m);
  Eigen::Matrix3d u = qr.matrixQR().triangularView<Eigen::Upper>();
  for (int i = 0; i < 3; ++i) {
    if (u(i, i) < 0.0) u.row(i) *= -1.0;
  }

  AxisDiagnostics axes;
  axes.true_from_commanded = u;
  for (int i = 0; i < 3; ++i) axes.scale_error_ppm(i) = (s.col(i).norm() - 1.0) * 1e6;
  const int pairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  for (int p = 0; p < 3; ++p) {
    const Eigen::Vector3d a = s.col(pairs[p][0]).normalized(), b = s.col(pairs[p][1]).normalized();
    axes.squareness_deg(p) = std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * kDegPerRad - 90.0;
  }
  // The sensor's side: -S = N Q (RQ through the QR of the row-reversed transpose, P the
  // reversal: (P m)^T = Q' U' gives m = (P U'^T P) (P Q'^T)).
  {
    Eigen::Matrix3d p = Eigen::Matrix3d::Zero();
    p(0, 2) = p(1, 1) = p(2, 0) = 1.0;
    const Eigen::HouseholderQR<Eigen::Matrix3d> rq((p * m).transpose());
    Eigen::Matrix3d n = p * Eigen::Matrix3d(rq.matrixQR().triangularView<Eigen::Upper>()).transpose() * p;
    for (int i = 0; i < 3; ++i) {
      if (n(i, i) < 0.0) n.col(i) *= -1.0;  // N D, D Q: the product unchanged
    }
    axes.sensor_side = n;
    axes.depth_shear = Eigen::Vector2d(n(0, 2), n(1, 2)) / n(2, 2);
  }
  // Fit residual, overall and per capture (the part shared by a capture's markers).
  std::vector<Eigen::Vector3d> capture_sum(index.captures, Eigen::Vector3d::Zero());
  std::vector<int> capture_count(index.captures, 0);
  double sum_sq = 0.0;
  int count = 0;
  for (const MarkerTrack& track : index.tracks) {
    forEachCentred(problem, index, track, use, [&](int o, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      const Eigen::Vector3d e = a - s * b;
      sum_sq += e.squaredNorm();
      capture_sum[obs[o].capture] += e;
      ++capture_count[obs[o].capture];
      ++count;
    });
  }
  axes.fit_rms_mm = count > 0 ? std::sqrt(sum_sq / count) : 0.0;
  double between = 0.0;
  for (int k = 0; k < index.captures; ++k) {
    if (capture_count[k] > 0) between += (capture_sum[k] / capture_count[k]).squaredNorm();
  }
  // 1 sigma: the capture positions' scatter with the noise of one capture's mean position, the
  // larger of the given noise and what the fit leaves per capture (3 (N - 1) - 9 dof). The
  // robot noise measured by a rigid rotation fit would include the axis errors themselves.
  const double sr = noise.robot_sigma_mm, ss = noise.sensor_sigma_mm;
  const int dof = 3 * (spread.count - 1) - 9;
  const double fitted = dof > 0 ? between / dof : 0.0;
  const double capture_var = std::max(sr * sr + (markers > 0 ? ss * ss / markers : ss * ss), fitted);
  const Eigen::Matrix3d scatter_inv = spread.scatter.inverse();
  Eigen::Vector3d component;
  for (int i = 0; i < 3; ++i) component(i) = std::sqrt(capture_var * scatter_inv(i, i));
  axes.scale_sigma_ppm = component * 1e6;
  axes.depth_shear_sigma = component.maxCoeff();
  axes.fit_dof = std::max(dof, 0);
  axes.capture_rms_mm = std::sqrt(fitted);
  for (int p = 0; p < 3; ++p) {
    axes.squareness_sigma_deg(p) = std::hypot(component(pairs[p][0]), component(pairs[p][1])) * kDegPerRad;
  }
  return axes;
}

bool depthShearNotable(const AxisDiagnostics& axes) {
  constexpr double kShearFloor = 0.0035;  // tan(0.2 deg)
  return axes.depth_shear.norm() > std::max(5.0 * axes.depth_shear_sigma, kShearFloor);
}

HandEyeProblem compensateGantryAxes(const HandEyeProblem& problem, const AxisDiagnostics& axes) {
  HandEyeProblem corrected = problem;
  if (problem.robot_mm.empty()) return corrected;
  const Eigen::Vector3d origin = problem.robot_mm[0];
  const Eigen::Matrix3d& u = axes.true_from_commanded;
  for (auto& r : corrected.robot_mm) r = origin + u * (r - origin);
  for (auto& c : corrected.contacts) c.base_mm = origin + u * (c.base_mm - origin);
  for (auto& c : corrected.checks) c.base_mm = origin + u * (c.base_mm - origin);
  return corrected;
}

namespace detail {

// depth_shear.h. The third direction need not fix the rotation, only show the shear beyond its sigma.
std::optional<DepthShearFinding> findDepthShear(const HandEyeProblem& problem, const ObservationIndex& index,
                                                const std::vector<char>& use, const NoiseModel& usual) {
  constexpr double kMinExtentMm = 10.0;
  const std::optional<AxisDiagnostics> axes = estimateGantryAxes(problem, index, use, usual, kMinExtentMm);
  if (!axes || !depthShearNotable(*axes)) return std::nullopt;
  const bool explains = axes->fit_dof > 0 && axes->capture_rms_mm <= 2.0 * usual.robot_sigma_mm;
  if (axes->fit_dof > 0 && !explains) return std::nullopt;  // something else is off too
  return DepthShearFinding{*axes, explains};
}

// depth_shear.h: the cause named first by noiseNotMoves and by the moves' check.
std::string depthShearCause(const AxisDiagnostics& axes, bool explains) {
  const Eigen::Vector2d& k = axes.depth_shear;
  const double deg = std::atan(k.norm()) * kDegPerRad;
  // The same map on the robot's side: the Z axis' lean against X and Y.
  const double lean_deg = std::hypot(axes.squareness_deg(1), axes.squareness_deg(2));
  std::string text = "the sensor's points shear with depth: per mm along its z they move " + num(k.x(), 4) +
                     " mm along its x and " + num(k.y(), 4) + " mm along its y (" + num(deg, 2) +
                     " deg, 1 sigma " + num(std::atan(axes.depth_shear_sigma) * kDegPerRad, 2) +
                     " deg), which a rigid sensor does not: a principal point off (in a depth map, cx or cy of "
                     "sensor.intrinsics), or a sensor whose own calibration is off; a gantry's Z axis " +
                     num(lean_deg, 2) + " deg off square reads the same, but a gantry's axes are square to 0.01-0.05 deg";
  text += explains ? " (these moves fit that at the robot's usual noise)"
                   : " (with 4 captures a mistyped robot position fits as well: one more capture moved along Z, by "
                     "another length, tells which)";
  return text;
}

}  // namespace detail

}  // namespace gantrycal::calib
