// The C axis that turns the tool only: calib/include/gantrycal/calib/c_axis/tool_axis.h.
#include "gantrycal/calib/c_axis/tool_axis.h"
#include "gantrycal/calib/angles.h"
#include "gantrycal/calib/common/statistics.h"

#include "c_axis/axis_model.h"
#include "common/text.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <optional>

namespace gantrycal::calib {

const char* toolAxisStatusName(ToolAxisStatus status) {
  switch (status) {
    case ToolAxisStatus::ok: return "ok";
    case ToolAxisStatus::invalid_input: return "invalid_input";
    case ToolAxisStatus::too_few_angles: return "too_few_angles";
    case ToolAxisStatus::span_too_small: return "span_too_small";
    case ToolAxisStatus::tool_on_axis: return "tool_on_axis";
    case ToolAxisStatus::touches_disagree: return "touches_disagree";
    case ToolAxisStatus::no_solution: return "no_solution";
  }
  return "unknown";
}

namespace {

/// "touch 3" (1-based) unless the caller names its touches (ToolAxisOptions::naming.contact).
std::string touchName(const ToolAxisOptions& options, int k) {
  return options.naming.contact ? options.naming.contact(k) : "touch " + std::to_string(k + 1);
}

using detail::num;
using detail::TouchCost;
using detail::tcpOffset;
using detail::tiltBasis;

/// The angle in (-pi, pi].
double wrap(double rad) { return std::remainder(rad, 2.0 * kPi); }

/// The part of the circle the angles cover, deg: 360 less the largest gap between them (taken
/// modulo 360); 0 for fewer than two.
double coverageDeg(const std::vector<double>& deg) {
  std::vector<double> on;
  for (const double d : deg) on.push_back(d - 360.0 * std::floor(d / 360.0));
  std::sort(on.begin(), on.end());
  if (on.size() < 2) return 0.0;
  double gap = on.front() + 360.0 - on.back();
  for (std::size_t i = 1; i < on.size(); ++i) gap = std::max(gap, on[i] - on[i - 1]);
  return 360.0 - gap;
}

/// The distinct values of `deg` (closer than `same` are one), sorted.
std::vector<double> distinctAngles(std::vector<double> deg, double same) {
  std::sort(deg.begin(), deg.end());
  std::vector<double> out;
  for (const double d : deg) {
    if (out.empty() || d - out.back() > same) out.push_back(d);
  }
  return out;
}

struct Start {
  double tilt[2] = {0, 0};
  double a[2] = {0, 0};
  double scale = 1.0;
};

/// Step 3: the closed-form start from the touches of the markers used (by marker slot).
std::optional<Start> closedFormStart(const std::vector<std::vector<int>>& by_marker,
                                     const std::vector<CAxisTouch>& touches) {
  // The circles' plane: each marker's -p_k centred, stacked; u its least-spread direction.
  Eigen::MatrixXd centred(0, 3);
  std::size_t most = 0;
  for (std::size_t m = 0; m < by_marker.size(); ++m) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const int k : by_marker[m]) mean -= touches[static_cast<std::size_t>(k)].robot_mm;
    mean /= static_cast<double>(by_marker[m].size());
    const Eigen::Index row = centred.rows();
    centred.conservativeResize(row + static_cast<Eigen::Index>(by_marker[m].size()), 3);
    for (std::size_t i = 0; i < by_marker[m].size(); ++i) {
      centred.row(row + static_cast<Eigen::Index>(i)) =
          (-touches[static_cast<std::size_t>(by_marker[m][i])].robot_mm - mean).transpose();
    }
    if (by_marker[m].size() > by_marker[most].size()) most = m;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred, Eigen::ComputeFullV);
  Eigen::Vector3d u = svd.matrixV().col(2);
  if (u.z() < 0.0) u = -u;
  if (!u.allFinite() || !(u.z() > 0.5)) return std::nullopt;  // not an axis near the gantry's Z
  Start start;
  const Eigen::Vector3d axis = Eigen::Vector3d::UnitZ().cross(u);
  if (axis.norm() > 1e-12) {
    const Eigen::Vector3d t = axis.normalized() * std::acos(std::clamp(u.z(), -1.0, 1.0));
    start.tilt[0] = t.x();
    start.tilt[1] = t.y();
  }
  double e1[3], e2[3], uu[3];
  tiltBasis(start.tilt, e1, e2, uu);
  const Eigen::Map<const Eigen::Vector3d> b1(e1), b2(e2);
  // The circle of the marker touched most, in the plane (Kasa: x^2 + y^2 + D x + E y + F = 0).
  const std::vector<int>& ks = by_marker[most];
  if (ks.size() < 3) return std::nullopt;
  Eigen::MatrixXd design(static_cast<Eigen::Index>(ks.size()), 3);
  Eigen::VectorXd rhs(static_cast<Eigen::Index>(ks.size()));
  std::vector<Eigen::Vector2d> xy;
  for (std::size_t i = 0; i < ks.size(); ++i) {
    const Eigen::Vector3d v = -touches[static_cast<std::size_t>(ks[i])].robot_mm;
    xy.emplace_back(v.dot(b1), v.dot(b2));
  }
  Eigen::Vector2d shift = Eigen::Vector2d::Zero();  // centred, for conditioning
  for (const auto& p : xy) shift += p;
  shift /= static_cast<double>(xy.size());
  for (std::size_t i = 0; i < xy.size(); ++i) {
    const Eigen::Vector2d p = xy[i] - shift;
    const auto r = static_cast<Eigen::Index>(i);
    design.row(r) << p.x(), p.y(), 1.0;
    rhs(r) = -p.squaredNorm();
  }
  const Eigen::Vector3d def = design.colPivHouseholderQr().solve(rhs);
  const Eigen::Vector2d centre(-def(0) / 2.0, -def(1) / 2.0);
  const double r2 = centre.squaredNorm() - def(2);
  if (!def.allFinite() || !(r2 > 0.0)) return std::nullopt;
  const double radius = std::sqrt(r2);
  // The angle of each touch about the centre is angle(-a) + s theta: s = +1 or -1, whichever
  // leaves the tighter phase, then the slope by least squares on the unwrapped angles.
  std::vector<double> psi, theta;
  for (std::size_t i = 0; i < ks.size(); ++i) {
    const Eigen::Vector2d d = xy[i] - shift - centre;
    psi.push_back(std::atan2(d.y(), d.x()));
    theta.push_back(radFromDeg(touches[static_cast<std::size_t>(ks[i])].c_deg));
  }
  double best_length = -1.0, phase = 0.0, sign = 1.0;
  for (const double s : {1.0, -1.0}) {
    double cx = 0.0, cy = 0.0;
    for (std::size_t i = 0; i < psi.size(); ++i) {
      cx += std::cos(psi[i] - s * theta[i]);
      cy += std::sin(psi[i] - s * theta[i]);
    }
    const double length = std::hypot(cx, cy);
    if (length > best_length) {
      best_length = length;
      phase = std::atan2(cy, cx);
      sign = s;
    }
  }
  double st = 0.0, sp = 0.0, stt = 0.0, stp = 0.0;
  const double n = static_cast<double>(psi.size());
  for (std::size_t i = 0; i < psi.size(); ++i) {
    const double unwrapped = phase + sign * theta[i] + wrap(psi[i] - phase - sign * theta[i]);
    st += theta[i];
    sp += unwrapped;
    stt += theta[i] * theta[i];
    stp += theta[i] * unwrapped;
  }
  const double det = n * stt - st * st;
  if (det > 1e-12) {
    start.scale = (n * stp - st * sp) / det;
    phase = (sp - start.scale * st) / n;
  } else {
    start.scale = sign;
  }
  // -a points at the phase at theta = 0.
  start.a[0] = -radius * std::cos(phase);
  start.a[1] = -radius * std::sin(phase);
  return start;
}

/// The touches by marker: every marker's (the order they first appear), and those the fit uses
/// (touched twice or more, or of known position) with their slots among all.
struct Groups {
  std::vector<std::vector<int>> by_marker;  ///< used markers: their touches
  std::vector<std::size_t> used_slots;      ///< used markers: their index into ToolAxisResult::markers
  std::size_t most_touched = 0;
  std::vector<double> angles;               ///< the used touches' C angles
};

/// Step 1's input checks; false, with result's message, when a value is not usable.
bool checkInput(const std::vector<CAxisTouch>& touches, const ToolAxisOptions& options, ToolAxisResult& result) {
  if (touches.empty()) {
    result.message = "no touch: touch one marker with the TCP at 4 or more C angles over 180 deg or more";
    return false;
  }
  for (std::size_t k = 0; k < touches.size(); ++k) {
    if (!touches[k].robot_mm.allFinite() || !std::isfinite(touches[k].c_deg)) {
      result.message = touchName(options, static_cast<int>(k)) + " has a value that is not a number";
      return false;
    }
  }
  if (!(options.touch_sigma_mm > 0.0) || !(options.robot_sigma_mm >= 0.0)) {
    result.message = "the touch noise must be above 0 mm";
    return false;
  }
  return true;
}

/// Step 1's grouping (markers touched once and not known are said and left out).
Groups groupTouches(const std::vector<CAxisTouch>& touches, const ToolAxisOptions& options, ToolAxisResult& result) {
  Groups g;
  std::vector<std::vector<int>>& by_marker = g.by_marker;
  std::vector<std::size_t>& used_slots = g.used_slots;
  std::vector<double>& angles = g.angles;
  std::size_t& most_touched = g.most_touched;
  std::map<int, std::size_t> slot;
  std::vector<std::vector<int>> all_by_marker;
  for (std::size_t k = 0; k < touches.size(); ++k) {
    const auto [it, added] = slot.emplace(touches[k].marker, all_by_marker.size());
    if (added) {
      all_by_marker.emplace_back();
      result.markers.push_back(touches[k].marker);
    }
    all_by_marker[it->second].push_back(static_cast<int>(k));
  }
  // Markers touched twice or more carry the axis; one touched once only fixes its own q_m.
  const auto isKnown = [&](int marker) {
    for (const auto& [id, base] : options.known_marker_base_mm) {
      if (id == marker && base.allFinite()) return true;
    }
    return false;
  };
  for (std::size_t m = 0; m < all_by_marker.size(); ++m) {
    if (all_by_marker[m].size() < 2 && !isKnown(result.markers[m])) {
      result.warnings.push_back(options.naming.ofMarker(result.markers[m]) +
                                " is touched once: one touch of a marker says nothing about the axis; not used");
      continue;
    }
    by_marker.push_back(all_by_marker[m]);
    used_slots.push_back(m);
    most_touched = std::max(most_touched, all_by_marker[m].size());
    for (const int k : all_by_marker[m]) {
      angles.push_back(touches[static_cast<std::size_t>(k)].c_deg);
      result.used[static_cast<std::size_t>(k)] = 1;
    }
  }
  return g;
}

/// Step 1's angles: enough of them, over enough of the turn; false, with the refusal, otherwise.
bool checkAngles(const Groups& g, const ToolAxisOptions& options, ToolAxisResult& result) {
  const std::vector<double> distinct = distinctAngles(g.angles, options.same_angle_deg);
  result.angles = static_cast<int>(distinct.size());
  result.span_deg = coverageDeg(distinct);
  if (result.angles < options.min_angles || g.most_touched < 3) {
    result.status = ToolAxisStatus::too_few_angles;
    result.message = result.angles < options.min_angles
                         ? "the touches of markers touched twice or more are at " + std::to_string(result.angles) +
                               " distinct C angle" + (result.angles == 1 ? "" : "s") + ", " +
                               std::to_string(options.min_angles) + " or more are needed"
                         : "no marker is touched at 3 or more C angles (the circle the TCP turns on needs 3 of one "
                           "marker)";
    result.message += ": touch one marker with the TCP at C = 0, 90, 180 and 270 deg (or more angles over 180 deg or "
                      "more)";
    return false;
  }
  if (result.span_deg < options.min_span_deg) {
    result.status = ToolAxisStatus::span_too_small;
    result.message = "the C angles cover " + num(result.span_deg, 1) + " deg of the turn, " + num(options.min_span_deg, 0) +
                     " deg or more are needed (the circle the TCP turns on is not determined by a short arc): touch "
                     "at angles over 180 deg or more, e.g. C = 0, 90, 180 and 270 deg";
    return false;
  }
  return true;
}

/// Step 2: true, with the message, when the touches' scatter is their noise's alone.
bool toolOnAxis(const Groups& g, const std::vector<CAxisTouch>& touches, const ToolAxisOptions& options, double sigma,
                ToolAxisResult& result) {
  // 2. The TCP on the axis: the touches' scatter about each marker's mean is their noise's alone.
  double scatter = 0.0;
  int scatter_dof = 0;
  for (const auto& ks : g.by_marker) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const int k : ks) mean += touches[static_cast<std::size_t>(k)].robot_mm;
    mean /= static_cast<double>(ks.size());
    for (const int k : ks) scatter += (touches[static_cast<std::size_t>(k)].robot_mm - mean).squaredNorm();
    scatter_dof += 3 * (static_cast<int>(ks.size()) - 1);
  }
  const double rms_scatter = std::sqrt(scatter / scatter_dof);  // per axis
  if (scatter / (sigma * sigma) <= chiSquareQuantile(options.gate_probability, scatter_dof)) {
    result.status = ToolAxisStatus::tool_on_axis;
    result.message = "the TCP stays where it is as C turns (the touches of each marker scatter " + num(rms_scatter, 3) +
                     " mm per axis, as the touches' noise " + num(sigma, 3) +
                     " mm alone does): the TCP is on the C axis, nothing needs calibrating; the axis's tilt cannot be "
                     "measured this way (it would need a TCP off the axis)";
    return true;
  }
  return false;
}

/// Steps 3 and 4's state: the parameters of (2), each marker's q_m and whether it is held.
struct Fit {
  double tilt[2] = {0, 0};
  double a[2] = {0, 0};
  double scale = 1.0;
  std::vector<Eigen::Vector3d> q;
  std::vector<char> known;
};

/// Steps 3 and 4: the start, the maximum likelihood and the covariance, into `fit` and result's
/// axis fields; false, with the refusal (no_solution), when either fails.
bool fitAxis(const Groups& g, const std::vector<CAxisTouch>& touches, const ToolAxisOptions& options, double sigma,
             Fit& fit, ToolAxisResult& result) {
  const std::vector<std::vector<int>>& by_marker = g.by_marker;
  const std::vector<std::size_t>& used_slots = g.used_slots;
  // 3. The start.
  const std::optional<Start> start = closedFormStart(by_marker, touches);
  if (!start) {
    result.status = ToolAxisStatus::no_solution;
    result.message = "the touches do not lie on circles about an axis near the gantry's Z: check that C turns "
                     "about Z and that each touch's C angle is the one it was made at";
    return false;
  }
  // 4. Maximum likelihood.
  double* tilt = fit.tilt;
  double* a = fit.a;
  double& scale = fit.scale;
  tilt[0] = start->tilt[0];
  tilt[1] = start->tilt[1];
  a[0] = start->a[0];
  a[1] = start->a[1];
  scale = start->scale;
  std::vector<Eigen::Vector3d>& q = fit.q;
  q.assign(by_marker.size(), Eigen::Vector3d::Zero());
  for (std::size_t m = 0; m < by_marker.size(); ++m) {
    for (const int k : by_marker[m]) {
      double offset[3];
      tcpOffset(tilt, a, &scale, radFromDeg(touches[static_cast<std::size_t>(k)].c_deg), offset);
      q[m] += touches[static_cast<std::size_t>(k)].robot_mm + Eigen::Map<Eigen::Vector3d>(offset);
    }
    q[m] /= static_cast<double>(by_marker[m].size());
  }
  // Known marker positions are held.
  std::vector<char>& known = fit.known;
  known.assign(by_marker.size(), 0);
  for (std::size_t m = 0; m < by_marker.size(); ++m) {
    for (const auto& [id, base] : options.known_marker_base_mm) {
      if (id == result.markers[used_slots[m]] && base.allFinite()) {
        q[m] = base;
        known[m] = 1;
      }
    }
  }
  ceres::Problem problem;
  for (std::size_t m = 0; m < by_marker.size(); ++m) {
    for (const int k : by_marker[m]) {
      const CAxisTouch& t = touches[static_cast<std::size_t>(k)];
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<TouchCost, 3, 2, 2, 1, 3>(
                                   new TouchCost{t.robot_mm, radFromDeg(t.c_deg), 1.0 / sigma}),
                               nullptr, tilt, a, &scale, q[m].data());
    }
  }
  for (std::size_t m = 0; m < by_marker.size(); ++m) {
    if (known[m] && problem.HasParameterBlock(q[m].data())) problem.SetParameterBlockConstant(q[m].data());
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = 100;
  solver_options.function_tolerance = 1e-14;
  solver_options.gradient_tolerance = 1e-14;
  solver_options.parameter_tolerance = 1e-13;
  solver_options.logging_type = ceres::SILENT;
  solver_options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    result.status = ToolAxisStatus::no_solution;
    result.message = "the fit of the C axis failed: " + summary.message;
    return false;
  }
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance covariance(covariance_options);
  const std::vector<std::pair<const double*, const double*>> blocks{
      {tilt, tilt}, {tilt, a}, {tilt, &scale}, {a, a}, {a, &scale}, {&scale, &scale}};
  if (!covariance.Compute(blocks, &problem)) {
    result.status = ToolAxisStatus::no_solution;
    result.message = "the C axis is not determined by these touches (its covariance is singular): touch at more "
                     "angles over 180 deg or more";
    return false;
  }
  std::vector<const double*> params{tilt, a, &scale};
  Eigen::Matrix<double, 5, 5, Eigen::RowMajor> c;
  covariance.GetCovarianceMatrix(params, c.data());
  detail::fillAxis(tilt, a, scale, c, result);
  result.marker_base_mm.assign(result.markers.size(), Eigen::Vector3d::Constant(std::nan("")));
  for (std::size_t m = 0; m < by_marker.size(); ++m) result.marker_base_mm[used_slots[m]] = q[m];

  return true;
}

/// The touches' chi-square about a fit (residuals against `sigma`), and its dof.
double chiSquareOf(const Groups& g, const std::vector<CAxisTouch>& touches, const Fit& fit, const ToolAxisResult& axis,
                   double sigma, int* dof, std::vector<Eigen::Vector3d>* residuals = nullptr, int* worst = nullptr) {
  int used = 0;
  double sum_sq = 0.0, worst_sq = -1.0;
  for (std::size_t m = 0; m < g.by_marker.size(); ++m) {
    for (const int k : g.by_marker[m]) {
      const CAxisTouch& t = touches[static_cast<std::size_t>(k)];
      const Eigen::Vector3d r = t.robot_mm + axis.tcpOffsetAt(t.c_deg) - fit.q[m];
      if (residuals) (*residuals)[static_cast<std::size_t>(k)] = r;
      sum_sq += r.squaredNorm();
      ++used;
      if (worst && r.squaredNorm() > worst_sq) {
        worst_sq = r.squaredNorm();
        *worst = k;
      }
    }
  }
  *dof = 3 * used - 5 - 3 * static_cast<int>(std::count(fit.known.begin(), fit.known.end(), 0));
  return sum_sq / (sigma * sigma);
}

/// Step 5's deletion diagnostic (Cook 1977): the chi-square of the other touches with touch `k`
/// left out and the axis fitted to them again, and its dof; +inf when they cannot be fitted. A
/// marker left with one touch (of unknown position) says nothing and goes too.
double chiSquareWithout(const Groups& g, const std::vector<CAxisTouch>& touches, const ToolAxisOptions& options,
                        double sigma, int k, const ToolAxisResult& like, int* dof) {
  Groups rest;
  for (std::size_t m = 0; m < g.by_marker.size(); ++m) {
    std::vector<int> ks;
    for (const int j : g.by_marker[m]) {
      if (j != k) ks.push_back(j);
    }
    const int marker = like.markers[g.used_slots[m]];
    const bool known = std::any_of(options.known_marker_base_mm.begin(), options.known_marker_base_mm.end(),
                                   [&](const auto& kb) { return kb.first == marker && kb.second.allFinite(); });
    if (ks.empty() || (ks.size() < 2 && !known)) continue;
    rest.most_touched = std::max(rest.most_touched, ks.size());
    rest.by_marker.push_back(ks);
    rest.used_slots.push_back(g.used_slots[m]);
  }
  ToolAxisResult scratch = like;
  Fit fit;
  *dof = 0;
  if (rest.by_marker.empty() || !fitAxis(rest, touches, options, sigma, fit, scratch)) {
    return std::numeric_limits<double>::infinity();
  }
  return chiSquareOf(rest, touches, fit, scratch, sigma, dof);
}

/// Step 5: the residuals against their noise; false, with the refusal, when they fail the gate.
/// Beyond it, the touch whose deletion lowers the chi-square most is tested against the others
/// (its deletion statistic over their own scatter, never below the prior, against F(3, their dof)
/// at the gate's probability shared by the touches, Bonferroni): it stands out, and is named; else
/// the touches are taken as noisier than their prior when there are dof enough to measure it (8
/// or more) and the scatter is within max_scatter_factor.
bool gateResiduals(const Groups& g, const std::vector<CAxisTouch>& touches, const ToolAxisOptions& options,
                   double sigma, const Fit& fit, ToolAxisResult& result) {
  int worst = -1;
  result.chi_square = chiSquareOf(g, touches, fit, result, sigma, &result.dof, &result.residual_mm, &worst);
  int used = 0;
  double sum_sq = 0.0;
  for (const auto& ks : g.by_marker) {
    for (const int k : ks) {
      sum_sq += result.residual_mm[static_cast<std::size_t>(k)].squaredNorm();
      ++used;
    }
  }
  result.rms_mm = std::sqrt(sum_sq / used);
  result.worst_touch = worst;
  if (result.dof <= 0) return true;
  result.chi_square_threshold = chiSquareQuantile(options.gate_probability, result.dof);
  const double reduced = result.chi_square / result.dof;
  if (result.chi_square > result.chi_square_threshold) {
    int suspect = -1, rest_dof = 0;
    double rest = std::numeric_limits<double>::infinity();
    for (const auto& ks : g.by_marker) {
      for (const int k : ks) {
        int dof = 0;
        const double without = chiSquareWithout(g, touches, options, sigma, k, result, &dof);
        if (without < rest) {
          rest = without;
          rest_dof = dof;
          suspect = k;
        }
      }
    }
    // The deletion statistic against the others' own scatter (never below their prior): an F(3,
    // rest dof) test at the gate's probability shared by the touches, as the noise is not taken
    // from the prior once the touches exceed it.
    bool stands_out = false;
    if (suspect >= 0 && rest_dof > 0 && std::isfinite(rest)) {
      const double noise_sq = std::max(1.0, rest / rest_dof);
      const double tail = (1.0 - options.gate_probability) / used;
      const double deletion = std::max(0.0, result.chi_square - rest);
      stands_out = (deletion / 3.0) / noise_sq > fQuantile(1.0 - tail, 3, rest_dof);
    }
    const bool noisier = !stands_out && result.dof >= 8 && std::sqrt(reduced) <= options.max_scatter_factor;
    if (!noisier) {
      const int named = stands_out ? suspect : worst;
      result.worst_touch = named;
      const CAxisTouch& t = touches[static_cast<std::size_t>(named)];
      const std::string which = touchName(options, named) + " (" + options.naming.ofMarker(t.marker) + " at C = " +
                                num(t.c_deg, 2) + " deg)";
      const std::string off = num(result.residual_mm[static_cast<std::size_t>(named)].norm(), 3);
      result.status = ToolAxisStatus::touches_disagree;
      result.touch_stands_out = stands_out;
      const double others = std::sqrt(std::max(1.0, rest / std::max(rest_dof, 1)));
      result.message = "the touches do not fit one turn of the C axis (they scatter " +
                       num(sigma * std::sqrt(reduced), 3) + " mm per axis against their noise " + num(sigma, 3) +
                       " mm); " +
                       (stands_out ? which + " stands out, " + off + " mm off, the others scattering " +
                                         num(others, 1) + " times their noise: a wrong C angle, a marker touched "
                                         "elsewhere, or a marker that moved; check its C angle and touch it again"
                                   : "they scatter " + num(std::sqrt(reduced), 1) +
                                         " times their noise and no one touch stands out (the worst, " + which + ", is " +
                                         off + " mm off): one or more bad touches (a wrong C angle, a marker touched "
                                         "elsewhere) or touches noisier than the touch's repeatability; check the C "
                                         "angles and touch again, with the TCP seated firmly");
      return false;
    }
    result.warnings.push_back("the touches scatter " + num(sigma * std::sqrt(reduced), 3) + " mm per axis, more than " +
                              "the " + num(sigma, 3) + " mm their noise was taken to be, and no one touch stands out "
                              "clearly (one a few tenths of a mm off would look the same: check the C angles): the "
                              "axis's 1 sigma uses what they scatter; set the touch's repeatability "
                              "(solve.contact_sigma_mm) if that is it");
  }
  // The sigmas as the touches scatter when that is more than their prior (reduced chi-square
  // above 1; Birge's ratio): never smaller than the prior gives.
  if (reduced > 1.0) {
    const double f = std::sqrt(reduced);
    result.touch_noise_factor = f;
    result.covariance *= reduced;
    result.tilt_sigma_deg *= f;
    result.radius_sigma_mm *= f;
    result.offset_sigma_mm *= f;
    result.encoder_scale_sigma *= f;
  }
  return true;
}

/// Step 6: what holds but should be known.
void addWarnings(const ToolAxisOptions& options, ToolAxisResult& result) {
  const double scale = result.encoder_scale;
  if (result.span_deg < options.advised_span_deg) {
    result.warnings.push_back("the C angles cover " + num(result.span_deg, 1) + " deg of the turn: touches over " +
                              num(options.advised_span_deg, 0) + " deg or more determine the tilt (now " +
                              num(result.tilt_sigma_deg, 4) + " deg 1 sigma) and the offset better");
  }
  if (scale < 0.0) {
    result.warnings.push_back("C counts the other way: a positive C turns the tool clockwise about the axis seen from "
                              "above (encoder scale " + num(scale, 5) + "); the result holds as measured, but check "
                              "which way the controller counts C: the dataset's angles are meant counter-clockwise");
  }
  const double off = std::abs(std::abs(scale) - 1.0);
  if (off > 3.0 * result.encoder_scale_sigma && off > 5e-4) {
    result.warnings.push_back("the C encoder reads " + num(100.0 * std::abs(1.0 / std::abs(scale) - 1.0), 2) +
                              " % " + (std::abs(scale) < 1.0 ? "more" : "less") + " than the axis turns (scale " +
                              num(std::abs(scale), 5) + " +- " + num(result.encoder_scale_sigma, 5) +
                              "): check the axis's gear ratio or steps per degree in the controller");
  }
}

}  // namespace

Eigen::Vector3d ToolAxisResult::tcpOffsetAt(double c_deg) const {
  // (1) with a = -offset: a (1 - cos) - (u x a) sin.
  const Eigen::Vector3d a = -offset_mm;
  const double phi = encoder_scale * radFromDeg(c_deg);
  return a * (1.0 - std::cos(phi)) - direction_base.cross(a) * std::sin(phi);
}

Eigen::Matrix3d ToolAxisResult::tcpOffsetCovariance(double c_deg) const {
  // The parameters of `covariance` back from the result (axisJets); (1)'s derivatives with
  // respect to them by Ceres' jets.
  using Jet = ceres::Jet<double, 5>;
  Jet tj[2], aj[2], sj;
  detail::axisJets(*this, 0, tj, aj, &sj);
  Jet out[3];
  tcpOffset(tj, aj, &sj, radFromDeg(c_deg), out);
  Eigen::Matrix<double, 3, 5> jacobian;
  for (int i = 0; i < 3; ++i) jacobian.row(i) = out[i].v.transpose();
  return jacobian * covariance * jacobian.transpose();
}

Eigen::Matrix3d ToolAxisResult::turnAt(double c_deg) const {
  return Eigen::AngleAxisd(encoder_scale * radFromDeg(c_deg), direction_base).toRotationMatrix();
}

Eigen::Vector3d ToolAxisResult::carriedAt(const Eigen::Vector3d& w_mm, double c_deg) const {
  const Eigen::Vector3d a = -offset_mm;
  return a + turnAt(c_deg) * (w_mm - a);
}

Eigen::Matrix3d ToolAxisResult::carriedCovariance(const Eigen::Vector3d& w_mm, double c_deg) const {
  // As tcpOffsetCovariance: a + Rot(u, s c)(w - a) = Rot w + (I - Rot) a, by jets in
  // (tilt, a_1, a_2, s).
  using Jet = ceres::Jet<double, 5>;
  Jet tj[2], aj[2], sj;
  detail::axisJets(*this, 0, tj, aj, &sj);
  Jet offset[3], turned[3];
  tcpOffset(tj, aj, &sj, radFromDeg(c_deg), offset);
  const Jet w[3] = {Jet(w_mm.x()), Jet(w_mm.y()), Jet(w_mm.z())};
  detail::turnAboutAxis(tj, &sj, radFromDeg(c_deg), w, turned);
  Eigen::Matrix<double, 3, 5> jacobian;
  for (int i = 0; i < 3; ++i) jacobian.row(i) = (turned[i] + offset[i]).v.transpose();
  return jacobian * covariance * jacobian.transpose();
}

ToolAxisResult solveToolAxis(const std::vector<CAxisTouch>& touches, const ToolAxisOptions& options) {
  ToolAxisResult result;
  result.residual_mm.assign(touches.size(), Eigen::Vector3d::Zero());
  result.used.assign(touches.size(), 0);
  // 1. The input, the touches by marker, the angles.
  if (!checkInput(touches, options, result)) return result;
  const Groups groups = groupTouches(touches, options, result);
  if (!checkAngles(groups, options, result)) return result;
  const double sigma = std::sqrt(options.touch_sigma_mm * options.touch_sigma_mm +
                                 options.robot_sigma_mm * options.robot_sigma_mm);
  // 2. The TCP on the axis: nothing to calibrate.
  if (toolOnAxis(groups, touches, options, sigma, result)) return result;
  // 3-4. The start, the maximum likelihood, the covariance.
  Fit fit;
  if (!fitAxis(groups, touches, options, sigma, fit, result)) return result;
  // 5. The residuals against their noise.
  if (!gateResiduals(groups, touches, options, sigma, fit, result)) return result;
  // 6. Warnings.
  addWarnings(options, result);
  result.status = ToolAxisStatus::ok;
  return result;
}

}  // namespace gantrycal::calib
