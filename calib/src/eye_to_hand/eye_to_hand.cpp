// The eye-to-hand solve (eye_to_hand.h): one function per step of the header's list.
#include "gantrycal/calib/eye_to_hand/eye_to_hand.h"

#include "gantrycal/calib/angles.h"
#include "gantrycal/calib/length_units.h"

#include "common/procrustes.h"
#include "common/text.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <utility>

namespace gantrycal::calib {
namespace {

/// The consensus's touch noise is at most this times the prior (as check_gate.h's max_touch_factor).
constexpr double kMaxConsensusTouchFactor = 3.0;

using detail::num;
using detail::skew;

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

void warn(EyeToHandResult& r, WarningKind kind, std::string message, Concerns about = {}) {
  r.warnings.push_back({kind, std::move(message), std::move(about)});
}

void fail(EyeToHandResult& r, Status status, std::string message, Concerns about = {}) {
  r.status = status;
  r.message = std::move(message);
  r.concerns = std::move(about);
}

// ---- 1. input checks -----------------------------------------------------------------------------

std::string validate(const EyeToHandProblem& p, const EyeToHandOptions& o, Concerns* about) {
  const NoiseModel& n = o.noise;
  for (const double s : {n.sensor_sigma_mm, n.contact_sigma_mm}) {
    if (!std::isfinite(s) || !(s > 0.0)) return "noise priors must be finite and > 0";
  }
  if (!(o.consensus_threshold_sigma > 0.0) || !(o.max_touch_condition > 1.0) || !(o.board_moved_threshold_sigma > 0.0)) {
    return "consensus_threshold_sigma and board_moved_threshold_sigma must be > 0, max_touch_condition > 1";
  }
  std::set<std::pair<int, int>> seen;
  for (std::size_t i = 0; i < p.observations.size(); ++i) {
    const MarkerObservation& ob = p.observations[i];
    if (ob.capture < 0 || ob.capture >= p.captures) {
      about->observation = static_cast<int>(i);
      return "observation " + std::to_string(i) + " names capture " + std::to_string(ob.capture) + " of " +
             std::to_string(p.captures);
    }
    if (ob.marker < 0 || !finite(ob.sensor_mm) || !std::isfinite(ob.weight) || !(ob.weight > 0.0)) {
      about->observation = static_cast<int>(i);
      about->captures = {ob.capture};
      return o.naming.ofMarker(ob.marker) + " in " + o.naming.ofCapture(ob.capture) +
             " has a non-finite position or a weight that is not > 0";
    }
    if (!seen.insert({ob.capture, ob.marker}).second) {
      about->observation = static_cast<int>(i);
      about->captures = {ob.capture};
      about->markers = {ob.marker};
      return o.naming.ofMarker(ob.marker) + " is observed twice in " + o.naming.ofCapture(ob.capture);
    }
  }
  std::set<int> touched;
  for (std::size_t c = 0; c < p.contacts.size(); ++c) {
    const TouchedMarker& t = p.contacts[c];
    if (t.marker < 0 || !finite(t.base_mm)) {
      about->contacts = {static_cast<int>(c)};
      return o.naming.ofContact(static_cast<int>(c)) + " has no valid marker or a non-finite base position";
    }
    if (!touched.insert(t.marker).second) {
      about->contacts = {static_cast<int>(c)};
      about->markers = {t.marker};
      return o.naming.ofContact(static_cast<int>(c)) + " touches " + o.naming.ofMarker(t.marker) +
             " again; list each touched marker once";
    }
  }
  for (std::size_t c = 0; c < p.checks.size(); ++c) {
    if (p.checks[c].marker < 0 || !finite(p.checks[c].base_mm)) {
      about->checks = {static_cast<int>(c)};
      return o.naming.ofCheck(static_cast<int>(c)) + " has no valid marker or a non-finite base position";
    }
  }
  for (const Eigen::Vector2d& b : p.board_mm) {
    if (!b.allFinite()) return "a board position is not finite";
  }
  if (std::string wrong = touchCovarianceProblem(p.contact_covariance_mm2, p.contacts.size(), "contact_covariance_mm2");
      !wrong.empty()) {
    return wrong;
  }
  return touchCovarianceProblem(p.check_covariance_mm2, p.checks.size(), "check_covariance_mm2");
}

// ---- 2. markers averaged, captures against each other, the sensor's noise ------------------------

struct MarkerViews {
  std::vector<int> observations;
};

std::map<int, MarkerViews> tracksOf(const EyeToHandProblem& p) {
  std::map<int, MarkerViews> tracks;
  for (std::size_t i = 0; i < p.observations.size(); ++i) tracks[p.observations[i].marker].observations.push_back(static_cast<int>(i));
  return tracks;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  const double hi = *mid;
  return 0.5 * (hi + *std::max_element(v.begin(), mid));
}

/// Each capture's markers against a reference per marker (the median over >= 3 captures, else the
/// mean); false when a capture's board had moved (the result's status set).
bool compareCaptures(const EyeToHandProblem& p, const EyeToHandOptions& o, const std::map<int, MarkerViews>& tracks,
                     EyeToHandResult& r) {
  if (p.captures < 2) return true;
  std::map<int, Eigen::Vector3d> reference;
  for (const auto& [marker, track] : tracks) {
    if (track.observations.size() < 2) continue;
    Eigen::Vector3d ref;
    for (int a = 0; a < 3; ++a) {
      std::vector<double> v;
      for (const int i : track.observations) v.push_back(p.observations[static_cast<std::size_t>(i)].sensor_mm(a));
      ref(a) = median(v);  // the mean for 2
    }
    reference[marker] = ref;
  }
  std::vector<Eigen::Vector3d> sum(static_cast<std::size_t>(p.captures), Eigen::Vector3d::Zero());
  std::vector<double> sq(static_cast<std::size_t>(p.captures), 0.0);
  std::vector<int> count(static_cast<std::size_t>(p.captures), 0);
  std::vector<double> all_abs;
  for (const MarkerObservation& ob : p.observations) {
    const auto it = reference.find(ob.marker);
    if (it == reference.end()) continue;
    const Eigen::Vector3d d = (ob.sensor_mm - it->second) * std::sqrt(ob.weight);
    const std::size_t k = static_cast<std::size_t>(ob.capture);
    sum[k] += d;
    sq[k] += d.squaredNorm();
    ++count[k];
    for (int a = 0; a < 3; ++a) all_abs.push_back(std::abs(d(a)));
  }
  // The captures that hold markers: a capture left out upstream (its board not found) counts
  // as none, so 3 views with one left out compare as 2.
  const int seen = static_cast<int>(std::count_if(count.begin(), count.end(), [](int n) { return n > 0; }));
  if (seen < 2) return true;
  // The noise scale: the prior, or with >= 3 captures the robust scatter of all deviations (a
  // moved capture among them is a minority); with 2 the prior alone (their deviations are equal).
  double scale = o.noise.sensor_sigma_mm;
  if (seen >= 3 && !all_abs.empty()) scale = std::max(scale, median(all_abs) / 0.6745);
  std::vector<int> moved;
  double worst = 0.0;
  for (int k = 0; k < p.captures; ++k) {
    EyeToHandCapture c;
    c.capture = k;
    c.markers = count[static_cast<std::size_t>(k)];
    if (c.markers > 0) {
      c.shift_mm = sum[static_cast<std::size_t>(k)] / c.markers;
      c.rms_mm = std::sqrt(sq[static_cast<std::size_t>(k)] / (3.0 * c.markers));
      c.sigma = c.rms_mm / scale;
      c.moved = c.sigma > o.board_moved_threshold_sigma;
    }
    if (c.moved) moved.push_back(k);
    worst = std::max(worst, c.rms_mm);
    r.captures.push_back(c);
  }
  if (moved.empty()) return true;
  Concerns about;
  about.captures = moved;
  std::string message;
  if (seen == 2 || 2 * moved.size() > static_cast<std::size_t>(seen)) {
    // Each capture's deviation is from the reference (with 2 captures their mean, half way
    // between them): 2 captures are twice their deviation apart.
    const double apart = seen == 2 ? 2.0 * worst : worst;
    message = "the captures see the board in different places (up to " + num(apart, 3) + " mm RMS per axis apart, " +
              num(apart / scale, 0) + " times the sensor's noise of " + num(scale, 3) +
              " mm): the board moved between captures (or the sensor did); fix the board and the sensor and capture "
              "again, or keep only the captures taken after the last move";
  } else {
    std::string names;
    for (std::size_t i = 0; i < moved.size(); ++i) {
      const EyeToHandCapture& c = r.captures[static_cast<std::size_t>(moved[i])];
      names += (i ? ", " : "") + o.naming.ofCapture(c.capture) + " (" + num(c.rms_mm, 3) + " mm RMS per axis, " +
               num(c.sigma, 0) + " sigma)";
    }
    message = names + (moved.size() == 1 ? " sees" : " see") +
              " the board elsewhere than the other captures: the board (or the sensor) moved between captures; "
              "remove " + (moved.size() == 1 ? "that capture" : "those captures") +
              " from dataset.yaml if the board moved only for it, or fix the board and capture again";
  }
  fail(r, Status::board_moved, message, about);
  return false;
}

/// Weighted mean of each marker over the captures and the sensor's noise from their scatter.
void averageMarkers(const EyeToHandProblem& p, const EyeToHandOptions& o, const std::map<int, MarkerViews>& tracks,
                    EyeToHandResult& r) {
  double ss = 0.0;
  int dof = 0;
  for (const auto& [marker, track] : tracks) {
    EyeToHandMarker m;
    m.marker = marker;
    m.captures = static_cast<int>(track.observations.size());
    for (const int i : track.observations) {
      const MarkerObservation& ob = p.observations[static_cast<std::size_t>(i)];
      m.mean_mm += ob.weight * ob.sensor_mm;
      m.weight_sum += ob.weight;
    }
    m.mean_mm /= m.weight_sum;
    for (const int i : track.observations) {
      const MarkerObservation& ob = p.observations[static_cast<std::size_t>(i)];
      ss += ob.weight * (ob.sensor_mm - m.mean_mm).squaredNorm();
    }
    dof += 3 * (m.captures - 1);
    m.sensor_mm = m.mean_mm;
    r.markers.push_back(m);
  }
  NoiseLevel& s = r.noise.sensor;
  s.prior_mm = o.noise.sensor_sigma_mm;
  s.dof = dof;
  s.measured_mm = dof > 0 ? std::sqrt(ss / dof) : 0.0;
  s.used_mm = dof >= 6 ? std::max(s.prior_mm, s.measured_mm) : s.prior_mm;
  const double var = s.used_mm * s.used_mm;
  for (EyeToHandMarker& m : r.markers) m.sigma_mm = std::sqrt(var / m.weight_sum);
}

// ---- 3. the board model --------------------------------------------------------------------------

/// Weighted least squares of x_m = o + bx a + by b; returns false without enough spread.
bool fitBoardModel(const std::vector<const EyeToHandMarker*>& ms, const std::vector<Eigen::Vector2d>& board,
                   const std::vector<double>& w, Eigen::Matrix3d* params, Eigen::Matrix3d* normal_inverse) {
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d aty = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < ms.size(); ++i) {
    const Eigen::Vector2d& b = board[static_cast<std::size_t>(ms[i]->marker)];
    const Eigen::Vector3d a(1.0, b.x(), b.y());
    ata += w[i] * a * a.transpose();
    aty += w[i] * a * ms[i]->mean_mm.transpose();
  }
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(ata);
  if (!lu.isInvertible()) return false;
  *normal_inverse = lu.inverse();
  *params = *normal_inverse * aty;  // rows: o, a, b
  return true;
}

void applyBoardModel(const EyeToHandProblem& p, const EyeToHandOptions& o, EyeToHandResult& r) {
  if (!o.use_board_model || p.board_mm.empty()) return;
  std::vector<const EyeToHandMarker*> ms;
  for (const EyeToHandMarker& m : r.markers) {
    if (m.marker < static_cast<int>(p.board_mm.size())) ms.push_back(&m);
  }
  if (ms.size() < 6) return;
  // Markers spread in two directions on the board (board_consistency.h's rule: the smaller
  // spread at least 1 % of the larger).
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto* m : ms) mean += p.board_mm[static_cast<std::size_t>(m->marker)];
  mean /= static_cast<double>(ms.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto* m : ms) {
    const Eigen::Vector2d d = p.board_mm[static_cast<std::size_t>(m->marker)] - mean;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  if (!(eig.eigenvalues()(0) > 1e-4 * eig.eigenvalues()(1))) return;

  const double s2 = r.noise.sensor.used_mm * r.noise.sensor.used_mm;
  std::vector<double> w;
  for (const auto* m : ms) w.push_back(m->weight_sum);
  Eigen::Matrix3d params, ninv;
  if (!fitBoardModel(ms, p.board_mm, w, &params, &ninv)) return;
  auto model = [&](const EyeToHandMarker& m, const Eigen::Matrix3d& prm) {
    const Eigen::Vector2d& b = p.board_mm[static_cast<std::size_t>(m.marker)];
    return Eigen::Vector3d(prm.row(0).transpose() + b.x() * prm.row(1).transpose() + b.y() * prm.row(2).transpose());
  };
  // Pass 1: the residual splits into the repeating bias and the averaged noise.
  double rss = 0.0, noise_var = 0.0;
  for (const auto* m : ms) {
    rss += (m->mean_mm - model(*m, params)).squaredNorm();
    noise_var += s2 / m->weight_sum;
  }
  const double n = static_cast<double>(ms.size());
  const double bias_var = std::max(0.0, rss / (3.0 * (n - 3.0)) - noise_var / n);
  // Pass 2: weighted by each mean's whole variance (bias + noise).
  w.clear();
  for (const auto* m : ms) w.push_back(1.0 / (bias_var + s2 / m->weight_sum));
  if (!fitBoardModel(ms, p.board_mm, w, &params, &ninv)) return;

  EyeToHandBoard& board = r.board;
  board.fitted = true;
  board.markers = static_cast<int>(ms.size());
  board.origin_mm = params.row(0).transpose();
  board.along_row = params.row(1).transpose();
  board.along_column = params.row(2).transpose();
  board.pitch_ratio = 0.5 * (board.along_row.norm() + board.along_column.norm());
  board.bias_sigma_mm = std::sqrt(bias_var);
  double rss2 = 0.0;
  for (EyeToHandMarker& m : r.markers) {
    if (m.marker >= static_cast<int>(p.board_mm.size())) continue;
    const Eigen::Vector2d& b = p.board_mm[static_cast<std::size_t>(m.marker)];
    const Eigen::Vector3d a(1.0, b.x(), b.y());
    const Eigen::Vector3d f = model(m, params);
    m.board_residual_mm = m.mean_mm - f;
    rss2 += m.board_residual_mm.squaredNorm();
    // The best linear unbiased predictor of the marker's true position: the model, pulled
    // towards the marker's own mean by the share of the bias in the residual's variance.
    const double own = s2 / m.weight_sum;
    const double k = bias_var / (bias_var + own);
    m.sensor_mm = f + k * m.board_residual_mm;
    const double fit_var = a.dot(ninv * a);  // the model's own prediction variance
    m.sigma_mm = std::sqrt(bias_var * own / (bias_var + own) + (1.0 - k) * (1.0 - k) * fit_var);
  }
  board.residual_rms_mm = std::sqrt(rss2 / (3.0 * n));
}

// ---- 4.-7. contacts: units, spread, consensus, fit, covariance ----------------------------------

struct Touch {
  int contact = 0;
  const EyeToHandMarker* marker = nullptr;
  Eigen::Vector3d base_mm = Eigen::Vector3d::Zero();
  double extra_var_mm2 = 0.0;  ///< beyond the touch's noise (EyeToHandProblem::contact_covariance_mm2)
};

struct SetFit {
  RigidFit fit;
  Matrix6d covariance = Matrix6d::Zero();
  bool covariance_ok = false;
};

double touchVar(const Touch& t, double contact_sigma) {
  return contact_sigma * contact_sigma + t.extra_var_mm2 + t.marker->sigma_mm * t.marker->sigma_mm;
}

Eigen::Matrix<double, 3, 6> jacobian(const Eigen::Matrix3d& R, const Eigen::Vector3d& x) {
  Eigen::Matrix<double, 3, 6> j;
  j.leftCols<3>() = -skew(R * x);  // p = exp([theta]x) R x + t
  j.rightCols<3>() = Eigen::Matrix3d::Identity();
  return j;
}

SetFit fitSet(const std::vector<Touch>& touches, const std::vector<int>& set, double contact_sigma) {
  std::vector<Eigen::Vector3d> from, to;
  std::vector<double> w;
  for (const int i : set) {
    const Touch& t = touches[static_cast<std::size_t>(i)];
    from.push_back(t.marker->sensor_mm);
    to.push_back(t.base_mm);
    w.push_back(1.0 / touchVar(t, contact_sigma));
  }
  SetFit s;
  s.fit = fitRigidWeighted(from, to, w);
  Matrix6d info = Matrix6d::Zero();
  for (std::size_t i = 0; i < from.size(); ++i) {
    const Eigen::Matrix<double, 3, 6> j = jacobian(s.fit.R, from[i]);
    info += w[i] * j.transpose() * j;
  }
  const Eigen::FullPivLU<Matrix6d> lu(info);
  if (lu.isInvertible()) {
    s.covariance = lu.inverse();
    s.covariance_ok = true;
  }
  return s;
}

Eigen::Vector3d residualOf(const SetFit& s, const Touch& t) {
  return s.fit.R * t.marker->sensor_mm + s.fit.t - t.base_mm;
}

/// Squared Mahalanobis distance of a touch's residual: members against the touch + marker noise,
/// others also against the fit's prediction.
double distanceSq(const SetFit& s, const Touch& t, bool member, double contact_sigma) {
  const Eigen::Vector3d r = residualOf(s, t);
  Eigen::Matrix3d cov = touchVar(t, contact_sigma) * Eigen::Matrix3d::Identity();
  if (!member && s.covariance_ok) {
    const Eigen::Matrix<double, 3, 6> j = jacobian(s.fit.R, t.marker->sensor_mm);
    cov += j * s.covariance * j.transpose();
  }
  return r.dot(cov.ldlt().solve(r));
}

double conditionOf(const std::vector<Touch>& touches, const std::vector<int>& set) {
  std::vector<Eigen::Vector3d> pts;
  for (const int i : set) pts.push_back(touches[static_cast<std::size_t>(i)].marker->sensor_mm);
  return spreadCondition(pts);
}

std::string markersOf(const std::vector<Touch>& touches, const std::vector<int>& set, const EyeToHandOptions& o) {
  std::string s;
  for (std::size_t i = 0; i < set.size(); ++i) {
    const Touch& t = touches[static_cast<std::size_t>(set[i])];
    s += (i ? ", " : "") + o.naming.ofContact(t.contact) + " (" + o.naming.ofMarker(t.marker->marker) + ")";
  }
  return s;
}

/// Markers far from the line of the touched ones: the farthest, then the farthest on the other
/// side (or, all on one side, far along the line from the first).
std::vector<int> suggestMarkers(const std::vector<Touch>& touches, const std::vector<int>& set,
                                const std::vector<EyeToHandMarker>& markers) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const int i : set) c += touches[static_cast<std::size_t>(i)].marker->sensor_mm;
  c /= static_cast<double>(set.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const int i : set) {
    const Eigen::Vector3d d = touches[static_cast<std::size_t>(i)].marker->sensor_mm - c;
    cov += d * d.transpose();
  }
  const Eigen::Vector3d u = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(2);
  auto perp = [&](const Eigen::Vector3d& x) {
    const Eigen::Vector3d d = x - c;
    return Eigen::Vector3d(d - d.dot(u) * u);
  };
  const EyeToHandMarker* first = nullptr;
  for (const EyeToHandMarker& m : markers) {
    if (!first || perp(m.sensor_mm).norm() > perp(first->sensor_mm).norm()) first = &m;
  }
  std::vector<int> out;
  if (!first || perp(first->sensor_mm).norm() < 1e-9) return out;
  out.push_back(first->marker);
  const Eigen::Vector3d e = perp(first->sensor_mm).normalized();
  const EyeToHandMarker* second = nullptr;
  double best = 0.0;
  for (const EyeToHandMarker& m : markers) {
    const double v = -perp(m.sensor_mm).dot(e);
    if (v > best) {
      best = v;
      second = &m;
    }
  }
  if (!second || best < 0.25 * perp(first->sensor_mm).norm()) {
    second = nullptr;
    best = 0.0;
    for (const EyeToHandMarker& m : markers) {
      const double v = perp(m.sensor_mm).norm() * std::abs((m.sensor_mm - first->sensor_mm).dot(u));
      if (v > best) {
        best = v;
        second = &m;
      }
    }
  }
  if (second && second != first) out.push_back(second->marker);
  return out;
}

/// The similarity scale s of base = s R x + t over `set` (Umeyama 1991, eq. (42)) and its 1
/// sigma from the touches' radial information; returned as the sensor's scale 1 / s.
struct ScaleFit {
  double sensor_vs_touches = 1.0;
  double sigma = 0.0;
  RigidFit fit;  ///< with R scaled: base = R x + t, R = s R0
};

ScaleFit fitScale(const std::vector<Touch>& touches, const std::vector<int>& set, double contact_sigma) {
  double wsum = 0.0;
  Eigen::Vector3d cx = Eigen::Vector3d::Zero(), cq = Eigen::Vector3d::Zero();
  std::vector<double> w;
  for (const int i : set) {
    const Touch& t = touches[static_cast<std::size_t>(i)];
    w.push_back(1.0 / touchVar(t, contact_sigma));
    wsum += w.back();
    cx += w.back() * t.marker->sensor_mm;
    cq += w.back() * t.base_mm;
  }
  cx /= wsum;
  cq /= wsum;
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  double sxx = 0.0;
  for (std::size_t k = 0; k < set.size(); ++k) {
    const Touch& t = touches[static_cast<std::size_t>(set[k])];
    h += w[k] * (t.base_mm - cq) * (t.marker->sensor_mm - cx).transpose();
    sxx += w[k] * (t.marker->sensor_mm - cx).squaredNorm();
  }
  const detail::Procrustes p = detail::procrustes(h);
  const double scale = p.trace_ds / sxx;  // Umeyama (42)
  ScaleFit out;
  out.fit.R = scale * p.rotation;
  out.fit.t = cq - out.fit.R * cx;
  out.sensor_vs_touches = 1.0 / scale;
  out.sigma = 1.0 / std::sqrt(sxx);  // d(scale) = sum w r.(x - cx) / sxx: variance 1 / sxx
  return out;
}

bool refuseCollinear(const std::vector<Touch>& touches, const std::vector<int>& set, const EyeToHandOptions& o,
                     EyeToHandResult& r) {
  const double cond = conditionOf(touches, set);
  r.touch_condition = cond;
  if (cond <= o.max_touch_condition) return false;
  r.suggested_markers = suggestMarkers(touches, set, r.markers);
  std::string suggest;
  for (std::size_t i = 0; i < r.suggested_markers.size(); ++i) {
    suggest += (i ? " and " : "") + o.naming.ofMarker(r.suggested_markers[i]);
  }
  Concerns about;
  for (const int i : set) about.contacts.push_back(touches[static_cast<std::size_t>(i)].contact);
  fail(r, Status::collinear_touches,
       "the touched markers " + markersOf(touches, set, o) + " lie " +
           (std::isfinite(cond) ? "nearly on one line (condition number " + num(cond, 1) + ", at most " +
                                      num(o.max_touch_condition, 0) + ")"
                                : std::string("on one line")) +
           ": the sensor's rotation about that line is not determined; touch also " +
           (suggest.empty() ? std::string("markers off that line") : suggest + ", far from that line,") +
           " (4 or more spread over the board: its corners)",
       about);
  return true;
}

/// The unique largest set of contacts agreeing with one rigid fit (header step 5); false with
/// the status set when there is none.
bool findConsensus(const std::vector<Touch>& touches, const EyeToHandOptions& o, std::vector<int>* inliers,
                   EyeToHandResult& r) {
  const int n = static_cast<int>(touches.size());
  const double thr = o.consensus_threshold_sigma * o.consensus_threshold_sigma;
  // The touch noise the consensus tests against: the prior, or what a fit to all the touches
  // scatters by (robustly: the median residual, chi-square(3)'s median 2.366 per 3 axes), at most
  // 3 times the prior: a cell whose touches are somewhat worse than the prior is not split into
  // "disagreeing" sets, while a gross touch (~1 mm against 0.03) still stands out.
  const double prior = o.noise.contact_sigma_mm;
  double sigma = prior;
  {
    std::vector<int> all_set(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) all_set[static_cast<std::size_t>(i)] = i;
    const SetFit f = fitSet(touches, all_set, sigma);
    std::vector<double> r2;
    for (const Touch& t : touches) r2.push_back(residualOf(f, t).squaredNorm());
    const double dof_factor = 3.0 * n / std::max(1.0, 3.0 * n - 6.0);  // the fit's own share
    const double measured = std::sqrt(median(r2) / 2.366 * dof_factor);
    sigma = std::max(sigma, std::min(kMaxConsensusTouchFactor * o.noise.contact_sigma_mm, measured));
  }
  std::set<std::vector<int>> found;
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      for (int c = b + 1; c < n; ++c) {
        std::vector<int> set{a, b, c};
        if (conditionOf(touches, set) > o.max_touch_condition) continue;
        for (int iter = 0; iter < 20; ++iter) {
          const SetFit f = fitSet(touches, set, sigma);
          std::vector<int> next;
          bool members_ok = true;
          for (int i = 0; i < n; ++i) {
            const bool member = std::find(set.begin(), set.end(), i) != set.end();
            const Touch& t = touches[static_cast<std::size_t>(i)];
            const bool agrees = distanceSq(f, t, member, sigma) <= thr;
            // The seed triple must agree within itself at the prior: a triple holding a bad touch
            // absorbs part of it, and only the prior's scale tells it from a good one.
            if (iter == 0 && member && distanceSq(f, t, true, prior) > thr) members_ok = false;
            if (agrees) next.push_back(i);
          }
          if (iter == 0 && !members_ok) {
            set.clear();  // the triple disagrees with itself
            break;
          }
          if (next.size() < 3 || conditionOf(touches, next) > o.max_touch_condition) {
            set.clear();
            break;
          }
          if (next == set) break;
          set = next;
        }
        if (set.size() >= 3) found.insert(set);
      }
    }
  }
  std::size_t largest = 0;
  for (const auto& s : found) largest = std::max(largest, s.size());
  std::vector<std::vector<int>> best;
  for (const auto& s : found) {
    if (s.size() == largest) best.push_back(s);
  }
  std::vector<int> all(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) all[static_cast<std::size_t>(i)] = i;
  if (best.size() == 1) {
    *inliers = best.front();
    return true;
  }
  Concerns about;
  for (const Touch& t : touches) about.contacts.push_back(t.contact);
  // Does a scale alone reconcile them (the sensor measuring long or short against the robot)?
  std::string scale_hint;
  {
    const ScaleFit sf = fitScale(touches, all, sigma);
    bool all_agree = true;
    for (const Touch& t : touches) {
      const Eigen::Vector3d res = sf.fit.R * t.marker->sensor_mm + sf.fit.t - t.base_mm;
      if (res.squaredNorm() / touchVar(t, sigma) > thr) all_agree = false;
    }
    const double off = sf.sensor_vs_touches - 1.0;
    if (all_agree && std::abs(off) > 4.0 * sf.sigma) {
      scale_hint = ". They all agree when the sensor's lengths are scaled: the sensor measures " +
                   num(100.0 * std::abs(off), 2) + " % " + (off < 0.0 ? "short" : "long") +
                   " against the robot (1 sigma " + num(100.0 * sf.sigma, 2) +
                   " %): have the sensor's calibration checked, or check the board's declared spacing";
    }
  }
  if (best.empty()) {
    // What a fit to all of them leaves, to show how far apart they are.
    const SetFit f = fitSet(touches, all, sigma);
    std::vector<std::pair<double, int>> res;
    for (int i = 0; i < n; ++i) res.push_back({residualOf(f, touches[static_cast<std::size_t>(i)]).norm(), i});
    std::sort(res.rbegin(), res.rend());
    std::string table;
    for (std::size_t i = 0; i < res.size() && i < 4; ++i) {
      table += (i ? ", " : "") + markersOf(touches, {res[i].second}, o) + " " + num(res[i].first, 3) + " mm";
    }
    fail(r, Status::no_contact_consensus,
         "the touched markers disagree with the board as the sensor sees it: no 3 of them agree within " +
             num(o.consensus_threshold_sigma, 1) + " sigma of the touch noise (" + num(sigma, 3) +
             " mm); residuals of a fit to all: " + table + (n >= 4 ? "" : " (with 3 touches a bad one cannot be named)") +
             scale_hint + ". Check the touched markers' [row, col] with `gantrycal inspect` and touch them again" +
             (n >= 4 ? "" : "; 4 or more let gantrycal find and leave out a bad touch"),
         about);
  } else {
    std::string groups;
    for (std::size_t i = 0; i < best.size() && i < 2; ++i) groups += (i ? "; and " : "") + markersOf(touches, best[i], o);
    fail(r, Status::no_contact_consensus,
         std::to_string(best.size()) + " sets of " + std::to_string(largest) +
             " touched markers each agree with the board but not with each other (" + groups +
             ")" + scale_hint + ": gantrycal cannot tell which touches are wrong; touch them again, or touch more "
             "markers spread over the board",
         about);
  }
  return false;
}

// ---- 8. checks -----------------------------------------------------------------------------------

void predictChecks(const EyeToHandProblem& p, const EyeToHandOptions& o, const std::map<int, const EyeToHandMarker*>& by_id,
                   double contact_sigma, EyeToHandResult& r) {
  const auto predict = [&](int marker) -> std::optional<CheckPrediction> {
    const auto it = by_id.find(marker);
    if (it == by_id.end()) return std::nullopt;
    const EyeToHandMarker& m = *it->second;
    CheckPrediction out;
    out.captures = m.captures;
    out.base_mm = r.rotation * m.sensor_mm + r.translation_mm;
    out.covariance_mm2 = m.sigma_mm * m.sigma_mm * Eigen::Matrix3d::Identity();
    if (r.uncertainty) {
      const Eigen::Matrix<double, 3, 6> j = jacobian(r.rotation, m.sensor_mm);
      out.covariance_mm2 += j * r.uncertainty->covariance * j.transpose();
    }
    return out;
  };
  evaluateChecks(p.checks, o.naming, contact_sigma, predict, r, p.check_covariance_mm2);
}

/// The checks' gate (common/calibration.h), with this mounting's causes of checks that are off.
bool gate(const EyeToHandProblem& p, const EyeToHandOptions& o, double contact_sigma, EyeToHandResult& r) {
  if (!r.uncertainty) return true;
  return gateCalibrationChecks(p.checks, o, contact_sigma,
                               "check the contacts' marker indices and units, and that neither the board nor the "
                               "sensor moved between the captures and the touches",
                               r);
}

/// Contacts ~1000, 10 or 25.4 times closer together than their markers in the sensor: metres,
/// centimetres or inches.
bool refuseUnits(const std::vector<Touch>& touches, const EyeToHandOptions& o, EyeToHandResult& r) {
  double best = 0.0;
  std::size_t a = 0, b = 0;
  for (std::size_t i = 0; i < touches.size(); ++i) {
    for (std::size_t j = i + 1; j < touches.size(); ++j) {
      const double d = (touches[i].marker->sensor_mm - touches[j].marker->sensor_mm).norm();
      if (d > best) {
        best = d;
        a = i;
        b = j;
      }
    }
  }
  if (!(best > 0.0)) return false;
  const double ratio = (touches[a].base_mm - touches[b].base_mm).norm() / best;
  for (const auto& [name, factor] : kForeignLengthUnits) {
    if (std::abs(ratio * factor - 1.0) >= 0.3) continue;
    Concerns about;
    about.contacts = {touches[a].contact, touches[b].contact};
    fail(r, Status::units_mismatch,
         markersOf(touches, {static_cast<int>(a)}, o) + " and " + markersOf(touches, {static_cast<int>(b)}, o) +
             " lie " + num(ratio * best, 4) + " apart as written, but the sensor sees their markers " + num(best, 1) +
             " mm apart: the contacts look like " + name + "; give every 'base' in mm (multiply by " + num(factor, 1) +
             ")",
         about);
    return true;
  }
  return false;
}

/// Step 4: a row per contact; the touches whose marker the sensor sees (the others named in a
/// warning).
std::vector<Touch> seenTouches(const EyeToHandProblem& p, const EyeToHandOptions& o,
                               const std::map<int, const EyeToHandMarker*>& by_id, EyeToHandResult& r) {
  std::vector<Touch> touches;
  for (std::size_t c = 0; c < p.contacts.size(); ++c) {
    ContactResult row;
    row.contact = static_cast<int>(c);
    row.marker = p.contacts[c].marker;
    const auto it = by_id.find(row.marker);
    if (it != by_id.end()) {
      row.captures = it->second->captures;
      touches.push_back({static_cast<int>(c), it->second, p.contacts[c].base_mm,
                         extraTouchVariance(p.contact_covariance_mm2, c)});
    } else {
      warn(r, WarningKind::contact_unseen,
           o.naming.ofContact(row.contact) + " (" + o.naming.ofMarker(row.marker) +
               ") is not seen in any capture and is not used",
           Concerns{{}, {row.marker}, {row.contact}, {}, -1});
    }
    r.contacts.push_back(row);
  }
  return touches;
}

/// Steps 6-7: the fit to the inliers, the touch noise from its residuals, the covariance, and
/// each contact's row; the touch noise used.
double fitInliers(const std::vector<Touch>& touches, const std::vector<int>& inliers, const EyeToHandOptions& o,
                  EyeToHandResult& r) {
  SetFit f = fitSet(touches, inliers, o.noise.contact_sigma_mm);
  // The residuals over their variance beside the touch's own (the marker's, and what a correction
  // adds, e.g. a C axis's offset at its angle): the touch noise at which they are chi-square(3n - 6).
  std::vector<double> r2, other;
  for (const int i : inliers) {
    const Touch& t = touches[static_cast<std::size_t>(i)];
    r2.push_back(residualOf(f, t).squaredNorm());
    other.push_back(t.marker->sigma_mm * t.marker->sigma_mm + t.extra_var_mm2);
  }
  const int dof = 3 * static_cast<int>(inliers.size()) - 6;
  NoiseLevel& cn = r.noise.contact;
  cn.prior_mm = o.noise.contact_sigma_mm;
  cn.dof = dof;
  cn.measured_mm = noiseFromResiduals(r2, other, dof);
  cn.used_mm = dof >= 3 ? std::max(cn.prior_mm, cn.measured_mm) : cn.prior_mm;
  r.noise.robot = NoiseLevel{};
  f = fitSet(touches, inliers, cn.used_mm);
  r.rotation = f.fit.R;
  r.translation_mm = f.fit.t;
  if (f.covariance_ok) r.uncertainty = uncertaintyOf(f.covariance);
  r.touch_condition = conditionOf(touches, inliers);
  double inlier_ss = 0.0;
  for (std::size_t i = 0; i < touches.size(); ++i) {
    const Touch& t = touches[i];
    ContactResult& row = r.contacts[static_cast<std::size_t>(t.contact)];
    row.inlier = std::find(inliers.begin(), inliers.end(), static_cast<int>(i)) != inliers.end();
    row.predicted_mm = f.fit.R * t.marker->sensor_mm + f.fit.t;
    row.residual_mm = row.predicted_mm - t.base_mm;
    row.residual_norm_mm = row.residual_mm.norm();
    row.disagreement_mm = row.residual_norm_mm;
    row.disagreement_sigma = std::sqrt(distanceSq(f, t, row.inlier, cn.used_mm));
    if (row.inlier) {
      inlier_ss += row.residual_mm.squaredNorm();
    } else {
      r.outlier_contacts.push_back(t.contact);
      warn(r, WarningKind::contact_left_out,
           o.naming.ofContact(t.contact) + " (" + o.naming.ofMarker(t.marker->marker) + ") is " +
               num(row.residual_norm_mm, row.residual_norm_mm < 1.0 ? 3 : 2) +
               " mm from where the other touched markers put it (" + num(row.disagreement_sigma, 0) +
               " sigma): a bad touch or a wrong marker index; it is left out, touch it again",
           Concerns{{}, {t.marker->marker}, {t.contact}, {}, -1});
    }
  }
  r.contact_rms_mm = std::sqrt(inlier_ss / (3.0 * static_cast<double>(inliers.size())));
  return cn.used_mm;
}

/// The touch frame's handedness against the sensor's, as far as touches on one plane show it.
/// The head touches the board's printed face from above (base +Z), and the sensor sees that
/// face, so it must look down at it: a fit that has it look up came from touches mirrored in the
/// board's plane (X or Y counted the other way, or exchanged), which Procrustes turns into a
/// rotation that flips the sensor to the far side. A Z counted downwards mirrors the touches
/// through a plane parallel to the board: no fit can show it (the board only moves along Z by
/// twice its height), so it is said unless robot_axes declares the axes. False: refused.
bool checkTouchHandedness(const std::vector<Touch>& touches, const std::vector<int>& inliers,
                          const EyeToHandOptions& o, EyeToHandResult& r) {
  const Eigen::Vector3d view = r.rotation * Eigen::Vector3d::UnitZ();
  if (view.z() > 0.5) {
    fail(r, Status::mirrored_frame,
         "the calibration puts the fixed sensor under the touched board, looking up at it (its optical axis " +
             num(std::acos(std::clamp(view.z(), -1.0, 1.0)) * kDegPerRad, 0) +
             " deg from base +Z), though the head touches the board's face from above: the touches are mirrored "
             "against the sensor's camera frame -- the robot's X or Y axis counts the other way (or X and Y are "
             "exchanged). Declare how the controller counts its axes in dataset.yaml, e.g. 'robot_axes: [x, -y, z]' "
             "(or [-x, y, z], [y, x, z]); the touches stay as the controller gave them");
    return false;
  }
  if (!o.robot_axes_declared) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const int i : inliers) c += touches[static_cast<std::size_t>(i)].base_mm;
    c /= static_cast<double>(inliers.size());
    const std::string looks = view.z() < -0.5 ? "X and Y are verified (the sensor looks down at the board)"
                                              : "nor X and Y (the sensor looks at the board from the side)";
    warn(r, WarningKind::handedness_unverified,
         "the touches lie in the board's plane, so they cannot show a robot Z that counts downwards (the calibration "
         "would then be " +
             num(2.0 * std::abs(c.z()), 1) + " mm off along Z, twice the board's height " + num(c.z(), 1) +
             " mm); " + looks + ". State how the controller counts its axes in dataset.yaml, 'robot_axes: [x, y, z]' "
             "(or [x, y, -z] for a Z that counts downwards), and this is not said again");
  }
  return true;
}

/// The sensor's scale against the touches (EyeToHandResult::sensor_vs_touches), a warning beyond
/// 4 sigma and 0.1 %.
void measureScale(const std::vector<Touch>& touches, const std::vector<int>& inliers, double contact_sigma,
                  EyeToHandResult& r) {
  const ScaleFit sf = fitScale(touches, inliers, contact_sigma);
  r.scale_measured = true;
  r.sensor_vs_touches = sf.sensor_vs_touches;
  r.sensor_vs_touches_sigma = sf.sigma;
  const double off = sf.sensor_vs_touches - 1.0;
  if (std::abs(off) > 4.0 * sf.sigma && std::abs(off) > 1e-3) {
    warn(r, WarningKind::sensor_vs_touches,
         "the sensor measures " + num(100.0 * std::abs(off), 2) + " % " + (off < 0.0 ? "short" : "long") +
             " against the touched markers (1 sigma " + num(100.0 * sf.sigma, 2) +
             " %): the rigid base_T_sensor absorbs it only near the touched markers; have the sensor's "
             "calibration checked");
  }
}

}  // namespace

EyeToHandResult solveEyeToHand(const EyeToHandProblem& p, const EyeToHandOptions& o) {
  EyeToHandResult r;
  Concerns about;
  if (const std::string wrong = validate(p, o, &about); !wrong.empty()) {
    fail(r, Status::invalid_input, wrong, about);
    return r;
  }
  if (p.captures < 1 || p.observations.empty()) {
    fail(r, Status::insufficient_data, "no capture sees a marker: capture the board on the table at least once");
    return r;
  }
  // 2. markers over the captures
  const std::map<int, MarkerViews> tracks = tracksOf(p);
  averageMarkers(p, o, tracks, r);
  if (!compareCaptures(p, o, tracks, r)) return r;
  // 3. the board model
  applyBoardModel(p, o, r);
  std::map<int, const EyeToHandMarker*> by_id;
  for (const EyeToHandMarker& m : r.markers) by_id[m.marker] = &m;

  // 4. the touched markers the sensor sees
  const std::vector<Touch> touches = seenTouches(p, o, by_id, r);
  if (touches.size() < 3) {
    Concerns few;
    for (const Touch& t : touches) few.contacts.push_back(t.contact);
    fail(r, Status::insufficient_data,
         std::to_string(touches.size()) + " touched marker" + (touches.size() == 1 ? " is" : "s are") +
             " seen by the sensor; a fixed sensor needs at least 3 touched markers not on one line, 4 or more spread "
             "over the board (its corners) so that a bad touch is found and named",
         few);
    return r;
  }
  if (refuseUnits(touches, o, r)) return r;
  std::vector<int> all(touches.size());
  for (std::size_t i = 0; i < touches.size(); ++i) all[i] = static_cast<int>(i);
  if (refuseCollinear(touches, all, o, r)) return r;

  // 5. consensus
  std::vector<int> inliers;
  if (!findConsensus(touches, o, &inliers, r)) return r;
  if (refuseCollinear(touches, inliers, o, r)) return r;

  // 6.-7. the fit, the touch noise from its residuals, the covariance
  const double contact_sigma = fitInliers(touches, inliers, o, r);
  if (!checkTouchHandedness(touches, inliers, o, r)) return r;
  measureScale(touches, inliers, contact_sigma, r);
  r.translation_redundant = inliers.size() >= 4;
  if (!r.translation_redundant) {
    warn(r, WarningKind::few_contacts,
         "the calibration rests on 3 touched markers: a bad touch among them would not be found; touch 4 or more "
         "spread over the board");
  }
  // 8. checks
  predictChecks(p, o, by_id, contact_sigma, r);
  r.status = Status::ok;
  gate(p, o, contact_sigma, r);
  return r;
}

}  // namespace gantrycal::calib
