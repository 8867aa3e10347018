#include "gantrycal/calib/eye_in_hand/move_consistency.h"

#include "gantrycal/calib/angles.h"
#include "gantrycal/calib/eye_in_hand/handedness.h"
#include "gantrycal/calib/eye_in_hand/rotation.h"

#include "common/text.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <utility>
#include <vector>

namespace gantrycal::calib {
namespace {

using detail::num;

/// One evaluation of the moves for the captures `use` keeps.
struct Evaluation {
  bool checked = false;
  bool ok = true;
  double scale = 1.0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< tool_R_sensor of the fit
  std::vector<PairMove> pairs;
  std::vector<double> misfit;              ///< |e_k| per capture
  std::vector<Eigen::Vector3d> misfit_vec; ///< e_k, base frame
  double misfit_limit = 0.0;
  std::vector<int> captures;               ///< captures with shared markers
};

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double c = a.normalized().dot(b.normalized());
  return std::acos(std::clamp(c, -1.0, 1.0)) * kDegPerRad;
}

/// The sensor positions (in a, in b) of every marker both captures see, the observations `use` keeps.
std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> sharedMarkers(const HandEyeProblem& problem,
                                                                       const ObservationIndex& index,
                                                                       const std::vector<char>& use, int a, int b) {
  const auto& obs = problem.observations;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> out;
  for (const MarkerTrack& t : index.tracks) {
    const MarkerObservation *pa = nullptr, *pb = nullptr;
    for (int i = t.begin; i < t.end; ++i) {
      const int o = index.order[i];
      if (!use[o]) continue;
      if (obs[o].capture == a) pa = &obs[o];
      if (obs[o].capture == b) pb = &obs[o];
    }
    if (pa && pb) out.emplace_back(pa->sensor_mm, pb->sensor_mm);
  }
  return out;
}

/// Mean displacement p_b - p_a of the markers both captures see (sensor frame) and their count.
std::pair<Eigen::Vector3d, int> sensorMove(const HandEyeProblem& problem, const ObservationIndex& index,
                                           const std::vector<char>& use, int a, int b) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  const auto shared = sharedMarkers(problem, index, use, a, b);
  for (const auto& [pa, pb] : shared) sum += pb - pa;
  const int n = static_cast<int>(shared.size());
  return {n > 0 ? Eigen::Vector3d(sum / n) : Eigen::Vector3d::Zero(), n};
}

/// `fit_scale` false: the robot is the ruler (s = 1; a sensor's own scale error of up to
/// floor_relative passes); true: s by least squares (a larger scale error, not a mistake).
Evaluation evaluate(const HandEyeProblem& problem, const ObservationIndex& index, const std::vector<char>& use,
                    const NoiseModel& noise, const MoveConsistencyOptions& options, bool fit_scale = false) {
  Evaluation e;
  const auto& obs = problem.observations;
  const int n_captures = static_cast<int>(problem.robot_mm.size());
  const Eigen::Matrix3d tool_R_base = problem.base_R_tool.transpose();
  // Centred data of (3) (rotation.h) with unit weights.
  struct Item { Eigen::Vector3d a, b; int capture; };
  std::vector<Item> items;
  std::vector<int> markers_in(static_cast<std::size_t>(n_captures), 0);
  for (const MarkerTrack& t : index.tracks) {
    Eigen::Vector3d p_mean = Eigen::Vector3d::Zero(), r_mean = Eigen::Vector3d::Zero();
    int n = 0;
    for (int i = t.begin; i < t.end; ++i) {
      const int o = index.order[i];
      if (!use[o]) continue;
      p_mean += obs[o].sensor_mm;
      r_mean += problem.robot_mm[obs[o].capture];
      ++n;
    }
    if (n < 2) continue;
    p_mean /= n;
    r_mean /= n;
    for (int i = t.begin; i < t.end; ++i) {
      const int o = index.order[i];
      if (!use[o]) continue;
      items.push_back({obs[o].sensor_mm - p_mean, -tool_R_base * (problem.robot_mm[obs[o].capture] - r_mean), obs[o].capture});
      ++markers_in[static_cast<std::size_t>(obs[o].capture)];
    }
  }
  for (int k = 0; k < n_captures; ++k) {
    if (markers_in[static_cast<std::size_t>(k)] > 0) e.captures.push_back(k);
  }
  if (e.captures.size() < 3) return e;
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  double d = 0.0;
  for (const Item& it : items) {
    h += it.b * it.a.transpose();
    d += it.a.squaredNorm();
  }
  const std::optional<Eigen::Matrix3d> r = procrustesRotation(h);
  if (!r || !(d > 0.0)) return e;
  const double c = fit_scale ? (r->transpose() * h).trace() / d : 1.0;  // b = c R a (Umeyama)
  if (!(c > 0.0)) return e;
  e.checked = true;
  e.scale = 1.0 / c;
  e.rotation = *r;
  const double sr = noise.robot_sigma_mm, ss = noise.sensor_sigma_mm;

  // Capture misfits: the mean residual of each capture's markers, base frame.
  e.misfit.assign(static_cast<std::size_t>(n_captures), 0.0);
  e.misfit_vec.assign(static_cast<std::size_t>(n_captures), Eigen::Vector3d::Zero());
  for (const Item& it : items) {
    e.misfit_vec[static_cast<std::size_t>(it.capture)] += problem.base_R_tool * (c * *r * it.a - it.b);
  }
  double longest = 0.0;
  for (const int k : e.captures) {
    e.misfit_vec[static_cast<std::size_t>(k)] /= markers_in[static_cast<std::size_t>(k)];
    e.misfit[static_cast<std::size_t>(k)] = e.misfit_vec[static_cast<std::size_t>(k)].norm();
  }
  // Pair lengths.
  for (std::size_t i = 0; i < e.captures.size(); ++i) {
    for (std::size_t j = i + 1; j < e.captures.size(); ++j) {
      PairMove p;
      p.a = e.captures[i];
      p.b = e.captures[j];
      const auto [move, shared] = sensorMove(problem, index, use, p.a, p.b);
      p.markers = shared;
      if (shared == 0) continue;
      p.robot_mm = (problem.robot_mm[p.b] - problem.robot_mm[p.a]).norm();
      p.sensor_mm = c * move.norm();
      p.error_mm = p.sensor_mm - p.robot_mm;
      const double sigma = std::sqrt(2.0 * sr * sr + 2.0 * ss * ss / shared);
      p.limit_mm = std::max(options.significance_sigma * sigma, options.floor_mm + options.floor_relative * p.robot_mm);
      p.consistent = std::abs(p.error_mm) <= p.limit_mm;
      e.ok &= p.consistent;
      longest = std::max(longest, p.robot_mm);
      e.pairs.push_back(p);
    }
  }
  const double sigma_k = std::sqrt(sr * sr + ss * ss);
  e.misfit_limit = std::max(options.significance_sigma * sigma_k, options.floor_mm + options.floor_relative * longest);
  for (const int k : e.captures) e.ok &= e.misfit[static_cast<std::size_t>(k)] <= e.misfit_limit;
  return e;
}

std::vector<char> without(const HandEyeProblem& problem, const std::vector<char>& use, int capture) {
  std::vector<char> u = use;
  for (std::size_t o = 0; o < u.size(); ++o) {
    if (problem.observations[o].capture == capture) u[o] = 0;
  }
  return u;
}

/// "capture 'y': the board moved 60.00 mm at 88.1 deg to the move to 'x', the robot says 62.00 mm
/// at 90.0 deg" for capture k against reference r and another capture q.
std::string moveSentence(const HandEyeProblem& problem, const ObservationIndex& index, const std::vector<char>& use,
                         double c, int k, int r, int q, const Naming& naming) {
  const Eigen::Vector3d m1 = problem.robot_mm[k] - problem.robot_mm[r];
  const Eigen::Vector3d m2 = problem.robot_mm[q] - problem.robot_mm[r];
  const Eigen::Vector3d s1 = sensorMove(problem, index, use, r, k).first / c;
  const Eigen::Vector3d s2 = sensorMove(problem, index, use, r, q).first / c;
  return naming.ofCapture(k) + ": from " + naming.ofCapture(r) + " the board moved " + num(s1.norm(), 2) + " mm at " +
         num(angleDeg(s1, s2), 1) + " deg to the move to " + naming.ofCapture(q) + ", the robot says " +
         num(m1.norm(), 2) + " mm at " + num(angleDeg(m1, m2), 1) + " deg";
}

/// Whether the robot positions of the captures `use` keeps span two directions (the rotation).
bool spansTwoDirections(const HandEyeProblem& problem, const std::vector<int>& captures) {
  if (captures.size() < 3) return false;
  const Eigen::Vector3d ev = robotSpread(problem, captures);
  return ev(2) > 0.0 && ev(1) > 1e-2 * ev(2);
}

/// The robot positions with base z negated: a left-handed robot frame made right-handed (any
/// other axis would do for the test; they differ by a rotation, which the fit absorbs).
HandEyeProblem zNegated(const HandEyeProblem& problem) {
  HandEyeProblem m = problem;
  for (Eigen::Vector3d& r : m.robot_mm) r.z() = -r.z();
  return m;
}

/// Which robot axis most likely counts the other way, from where the sensor looks once the frame
/// is made right-handed: a gantry's sensor looks down at the board on its table. `z_negated` is
/// the fit of the moves with base z negated (tool_R_sensor in that frame). The cause and the
/// dataset.yaml key that declares it.
std::pair<std::string, std::string> mirroredAxis(const HandEyeProblem& problem, const Evaluation& z_negated) {
  const Eigen::Vector3d view = problem.base_R_tool * z_negated.rotation * Eigen::Vector3d::UnitZ();
  // Negating z: the view as fitted; negating x or y instead: the same view turned 180 deg about
  // z, which keeps its z. Looking down with z negated names Z; looking up, X or Y.
  if (view.z() < -0.5) {
    return {"the robot's Z axis counts downwards (negated, the sensor looks down at the board; as given it would "
            "look up)",
            "'robot_axes: [x, y, -z]'"};
  }
  if (view.z() > 0.5) {
    return {"the robot's X or Y axis counts the other way (with either negated the sensor looks down at the board)",
            "'robot_axes: [x, -y, z]' (or [-x, y, z])"};
  }
  return {"one robot axis counts the other way", "'robot_axes: [x, y, -z]' for a Z that counts downwards"};
}

/// Hypothesis 1: two captures' robot positions swapped -- the exchange after which every move
/// agrees, the one that fits best when several do.
std::optional<std::pair<int, int>> swappedPair(const HandEyeProblem& problem, const ObservationIndex& index,
                                               const std::vector<char>& use, const NoiseModel& noise,
                                               const MoveConsistencyOptions& options, const Evaluation& all) {
  std::optional<std::pair<int, int>> swapped;
  double best = INFINITY;
  for (std::size_t i = 0; i < all.captures.size(); ++i) {
    for (std::size_t j = i + 1; j < all.captures.size(); ++j) {
      HandEyeProblem exchanged = problem;
      std::swap(exchanged.robot_mm[all.captures[i]], exchanged.robot_mm[all.captures[j]]);
      const Evaluation e = evaluate(exchanged, index, use, noise, options);
      if (!e.checked || !e.ok) continue;
      const double worst = *std::max_element(e.misfit.begin(), e.misfit.end());
      if (worst < best) {
        best = worst;
        swapped = std::make_pair(all.captures[i], all.captures[j]);
      }
    }
  }
  return swapped;
}

/// Hypothesis 2: the captures whose leaving out makes the rest agree (one capture off: its
/// robot position, or the board moved before it).
std::vector<int> offCandidates(const HandEyeProblem& problem, const ObservationIndex& index,
                               const std::vector<char>& use, const NoiseModel& noise,
                               const MoveConsistencyOptions& options, const Evaluation& all) {
  std::vector<int> candidates;
  for (const int k : all.captures) {
    if (all.captures.size() >= 4) {
      const Evaluation e = evaluate(problem, index, without(problem, use, k), noise, options);
      if (e.checked && e.ok) candidates.push_back(k);
    } else {
      // Three captures: the pairs without k agree, every pair with k disagrees.
      bool fits = true;
      for (const PairMove& p : all.pairs) fits &= (p.a == k || p.b == k) ? !p.consistent : p.consistent;
      if (fits) candidates.push_back(k);
    }
  }
  return candidates;
}

/// How far capture k's robot position is from where the others (>= 3, their fit `others`,
/// made without k; `use` still holds k's observations) put it: robot_k = mean_j [mean_q (robot_q + B R s p_jq) - B R s p_jk] over the
/// markers k shares with them (t cancels); its robot position minus that is the offset.
Eigen::Vector3d offsetFromOthers(const HandEyeProblem& problem, const ObservationIndex& index,
                                 const std::vector<char>& use, const Evaluation& others, int k) {
  const Eigen::Matrix3d m = problem.base_R_tool * others.rotation / others.scale;
  const auto& obs = problem.observations;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (const MarkerTrack& t : index.tracks) {
    Eigen::Vector3d base = Eigen::Vector3d::Zero();
    int seen = 0;
    const MarkerObservation* in_k = nullptr;
    for (int i = t.begin; i < t.end; ++i) {
      const int o = index.order[i];
      if (!use[o]) continue;
      if (obs[o].capture == k) {
        in_k = &obs[o];
      } else {
        base += problem.robot_mm[obs[o].capture] + m * obs[o].sensor_mm;
        ++seen;
      }
    }
    if (!in_k || seen == 0) continue;
    sum += base / seen - m * in_k->sensor_mm;
    ++n;
  }
  return n > 0 ? Eigen::Vector3d(problem.robot_mm[k] - sum / n) : Eigen::Vector3d::Zero();
}

}  // namespace

namespace {

/// The captures among `captures` (spanning 3 directions) without each of which the others' robot
/// positions lie in one plane spanning 2 directions (the spread's criterion of
/// spansThreeDirections): a mirror of the moves is that capture's position reflected through it.
std::vector<int> offPlaneAlone(const HandEyeProblem& problem, const std::vector<int>& captures) {
  std::vector<int> alone;
  for (const int k : captures) {
    std::vector<int> rest;
    for (const int q : captures) {
      if (q != k) rest.push_back(q);
    }
    const Eigen::Vector3d ev = robotSpread(problem, rest);
    if (rest.size() >= 3 && ev(0) <= 1e-3 * ev(2) && ev(1) > 1e-3 * ev(2)) alone.push_back(k);
  }
  return alone;
}

/// What a mirror of the moves also fits when captures lie alone out of the others' plane
/// (offPlaneAlone): "; or else the robot position of ... is off ...", empty when none does.
std::string offPlaneNote(const HandEyeProblem& problem, const std::vector<int>& captures, const Naming& naming) {
  const std::vector<int> lone = offPlaneAlone(problem, captures);
  if (lone.size() == 1) {
    // One capture off the others' plane: its move out of it reversed is the same mirror.
    return "; or else the robot position of " + naming.ofCapture(lone.front()) +
           " is off: it is the only capture out of the others' plane, and its move out of it reversed looks the "
           "same as a mirror (check its robot position first; if it is right, declare the axes)";
  }
  if (!lone.empty() && lone.size() == captures.size()) {
    // Four captures: each alone out of the plane of the other three.
    return "; or else one robot position is off: with " + std::to_string(lone.size()) +
           " captures any one of them reflected through the plane of the others looks the same as a mirror (check "
           "them first; a fifth capture moved along Z tells which)";
  }
  if (lone.empty()) return {};
  std::string names;
  for (std::size_t i = 0; i < lone.size(); ++i) {
    names += (i == 0 ? "" : i + 1 == lone.size() ? " or " : ", ") + naming.ofCapture(lone[i]);
  }
  return "; or else the robot position of " + names +
         " is off: each is alone out of the plane of the others, and its move out of it reversed looks the same as "
         "a mirror (check them first; more captures moved along Z tell which)";
}

}  // namespace

MoveConsistency checkMoveConsistency(const HandEyeProblem& problem, const ObservationIndex& index,
                                     const std::vector<char>& use, const NoiseModel& noise,
                                     const MoveConsistencyOptions& options, const Naming& naming) {
  MoveConsistency result;
  const Evaluation all = evaluate(problem, index, use, noise, options);
  result.checked = all.checked;
  result.ok = all.ok;
  result.scale = all.scale;
  result.pairs = all.pairs;
  result.capture_misfit_mm = all.misfit;
  result.misfit_limit_mm = all.misfit_limit;
  if (!all.checked || all.ok) return result;
  const double c = 1.0 / all.scale;

  // Hypothesis 0: a mirrored robot frame (moves spanning 3 directions). Before the swap: two
  // captures' positions exchanged between equal moves along x and y are a mirror too.
  const std::optional<std::pair<int, int>> swapped = swappedPair(problem, index, use, noise, options, all);
  if (spansThreeDirections(problem, all.captures)) {
    const HandEyeProblem flipped = zNegated(problem);
    Evaluation mirrored = evaluate(flipped, index, use, noise, options);
    if (mirrored.checked && !mirrored.ok) mirrored = evaluate(flipped, index, use, noise, options, true);
    if (mirrored.checked && mirrored.ok) {
      result.mirrored = true;
      const auto axis = mirroredAxis(problem, mirrored);
      result.message =
          "the robot's moves are a mirror image of what the sensor saw: they agree once one robot axis is negated "
          "(as given, they disagree by up to " +
          num(*std::max_element(all.misfit.begin(), all.misfit.end()), 2) +
          " mm), so the robot's frame is left-handed against the sensor's camera frame: " +
          axis.first + ". Declare how the controller counts its axes in dataset.yaml, e.g. " + axis.second +
          " (the robot positions and touches stay as the controller gave them)";
      if (swapped) {
        result.message += "; or else the robot positions of " + naming.ofCapture(swapped->first) + " and " +
                          naming.ofCapture(swapped->second) + " are swapped (exchanged, the moves agree too)";
      }
      result.message += offPlaneNote(problem, all.captures, naming);
      return result;
    }
  }

  result.swapped = swapped;
  if (result.swapped) {
    const auto [a, b] = *result.swapped;
    result.message = "the robot positions of " + naming.ofCapture(a) + " and " + naming.ofCapture(b) +
                     " look swapped: exchanged, every move agrees with what the sensor saw (as given, the move between "
                     "them and the others disagree by up to " +
                     num(*std::max_element(all.misfit.begin(), all.misfit.end()), 2) +
                     " mm); exchange their robot positions in the dataset";
    return result;
  }

  const std::vector<int> candidates = offCandidates(problem, index, use, noise, options, all);
  if (candidates.size() == 1) {
    const int k = candidates.front();
    result.off = k;
    std::vector<int> rest;
    for (const int q : all.captures) {
      if (q != k) rest.push_back(q);
    }
    result.off_droppable = rest.size() >= 3 && spansTwoDirections(problem, rest);
    // How far off: its misfit in the fit of the others (with >= 3 others), else its length error.
    double off_mm = 0.0;
    if (rest.size() >= 3) {
      const Evaluation others = evaluate(problem, index, without(problem, use, k), noise, options);
      result.off_by_mm = offsetFromOthers(problem, index, use, others, k);
      off_mm = result.off_by_mm.norm();
    } else {
      for (const PairMove& p : all.pairs) {
        if (p.a == k || p.b == k) off_mm = std::max(off_mm, std::abs(p.error_mm));
      }
    }
    const int r = rest[0];
    const int q = rest.size() > 1 ? rest[1] : rest[0];
    result.message = moveSentence(problem, index, use, c, k, r, q, naming) +
                     ": the board moved, or the robot position of " + naming.ofCapture(k) + " is off by about " +
                     num(off_mm, 2) + " mm; check its robot position and that the board is fixed to the table";
    return result;
  }

  // Neither, but one common scale explains it: a sensor's own scale (sensor_scale.h corrects it).
  const Evaluation scaled = evaluate(problem, index, use, noise, options, true);
  if (scaled.checked && scaled.ok) {
    result.ok = true;
    result.scale = scaled.scale;
    result.pairs = scaled.pairs;
    result.capture_misfit_mm = scaled.misfit;
    result.misfit_limit_mm = scaled.misfit_limit;
    return result;
  }
  // Neither: name the worst pair.
  const auto worst = std::max_element(all.pairs.begin(), all.pairs.end(), [](const PairMove& x, const PairMove& y) {
    return std::abs(x.error_mm) - x.limit_mm < std::abs(y.error_mm) - y.limit_mm;
  });
  result.message = "the robot's moves disagree with what the sensor saw";
  if (worst != all.pairs.end()) {
    result.message += " (" + naming.ofCapture(worst->a) + " to " + naming.ofCapture(worst->b) + ": the board moved " +
                      num(worst->sensor_mm, 2) + " mm, the robot says " + num(worst->robot_mm, 2) + " mm)";
  }
  result.message += "; no single capture explains it: check the robot positions of every capture, and that the board "
                    "did not move between captures";
  return result;
}

std::vector<PairMove> pairLengths(const HandEyeProblem& problem, const ObservationIndex& index,
                                  const std::vector<char>& use) {
  std::vector<PairMove> out;
  const int n = static_cast<int>(problem.robot_mm.size());
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      const auto [move, shared] = sensorMove(problem, index, use, a, b);
      if (shared == 0) continue;
      PairMove p;
      p.a = a;
      p.b = b;
      p.markers = shared;
      p.robot_mm = (problem.robot_mm[b] - problem.robot_mm[a]).norm();
      p.sensor_mm = move.norm();
      p.error_mm = p.sensor_mm - p.robot_mm;
      out.push_back(p);
    }
  }
  return out;
}

std::string sharedRobotPosition(const HandEyeProblem& problem, const ObservationIndex& index,
                                const Naming& naming, Concerns* about) {
  constexpr double kSameMm = 1.0, kMovedMm = 5.0;
  const std::vector<char> all(problem.observations.size(), 1);
  const int n = static_cast<int>(problem.robot_mm.size());
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      if ((problem.robot_mm[b] - problem.robot_mm[a]).norm() > kSameMm) continue;
      const auto [move, shared] = sensorMove(problem, index, all, a, b);
      if (shared < 3 || move.norm() <= kMovedMm) continue;
      about->captures = {a, b};
      return naming.ofCapture(a) + " and " + naming.ofCapture(b) + " have the same robot position " +
             detail::vec(problem.robot_mm[a], 1) + " but the sensor saw the board " + num(move.norm(), 2) +
             " mm apart in them: one of them was given the other's robot position; write the position each was "
             "captured at";
    }
  }
  return {};
}

std::optional<TurnedCapture> turnedCapture(const HandEyeProblem& problem, const ObservationIndex& index,
                                           const std::vector<char>& use, double min_turn_deg) {
  const int n = static_cast<int>(problem.robot_mm.size());
  if (n < 3) return std::nullopt;  // with two, which one turned cannot be told
  // The turn of capture b against a, from the markers both saw (>= 4, not on one line), and the
  // angle noise cannot explain: 8 sigma of it (sigma ~ the residual per axis over sqrt(n) times the
  // markers' RMS distance from their centre), at least min_turn_deg.
  struct Turn {
    Eigen::AngleAxisd rotation;
    double threshold_deg;
  };
  const auto turn = [&](int a, int b) -> std::optional<Turn> {
    const auto pairs = sharedMarkers(problem, index, use, a, b);
    if (pairs.size() < 4) return std::nullopt;
    Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
    for (const auto& [pa, pb] : pairs) {
      ca += pa;
      cb += pb;
    }
    ca /= static_cast<double>(pairs.size());
    cb /= static_cast<double>(pairs.size());
    // Horn's closed form (J. Opt. Soc. Am. A 4(4), 1987, sec. 4): the rotation taking a to b is
    // the unit quaternion of N's largest eigenvalue, N built from S = sum (a - ca)(b - cb)^T.
    Eigen::Matrix3d s = Eigen::Matrix3d::Zero(), spread = Eigen::Matrix3d::Zero();
    for (const auto& [pa, pb] : pairs) {
      s += (pa - ca) * (pb - cb).transpose();
      spread += (pa - ca) * (pa - ca).transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> shape(spread);
    if (!(shape.eigenvalues()(1) > 1e-6 * shape.eigenvalues()(2))) return std::nullopt;  // on one line
    Eigen::Matrix4d nm;
    nm << s(0, 0) + s(1, 1) + s(2, 2), s(1, 2) - s(2, 1), s(2, 0) - s(0, 2), s(0, 1) - s(1, 0),  //
        s(1, 2) - s(2, 1), s(0, 0) - s(1, 1) - s(2, 2), s(0, 1) + s(1, 0), s(2, 0) + s(0, 2),    //
        s(2, 0) - s(0, 2), s(0, 1) + s(1, 0), -s(0, 0) + s(1, 1) - s(2, 2), s(1, 2) + s(2, 1),   //
        s(0, 1) - s(1, 0), s(2, 0) + s(0, 2), s(1, 2) + s(2, 1), -s(0, 0) - s(1, 1) + s(2, 2);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(nm);
    const Eigen::Vector4d q = eig.eigenvectors().col(3);
    const Eigen::Quaterniond rotation = Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized();
    double residual = 0.0;
    for (const auto& [pa, pb] : pairs) residual += ((pb - cb) - rotation * (pa - ca)).squaredNorm();
    const double count = static_cast<double>(pairs.size());
    const double sigma_rad = std::sqrt(residual / (3.0 * count)) / std::sqrt(spread.trace());
    return Turn{Eigen::AngleAxisd(rotation), std::max(min_turn_deg, 8.0 * sigma_rad * kDegPerRad)};
  };
  std::vector<std::optional<Turn>> turns(static_cast<std::size_t>(n) * n);
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) turns[static_cast<std::size_t>(a) * n + b] = turn(a, b);
  }
  const auto between = [&](int a, int b) -> const std::optional<Turn>& {
    return turns[static_cast<std::size_t>(std::min(a, b)) * n + std::max(a, b)];
  };
  std::optional<TurnedCapture> found;
  for (int k = 0; k < n; ++k) {
    TurnedCapture c;
    c.capture = k;
    c.turn_deg = INFINITY;
    bool against_all = true, others_agree = true;
    for (int a = 0; a < n && against_all && others_agree; ++a) {
      if (a == k) continue;
      const auto& t = between(a, k);
      if (!t) continue;
      const double deg = t->rotation.angle() * kDegPerRad;
      against_all = deg > t->threshold_deg;
      if (deg < c.turn_deg) {
        c.turn_deg = deg;
        c.axis_sensor = t->rotation.axis();
      }
      for (int b = a + 1; b < n && others_agree; ++b) {
        if (b == k) continue;
        if (const auto& u = between(a, b)) others_agree = u->rotation.angle() * kDegPerRad <= u->threshold_deg;
      }
    }
    if (!against_all || !others_agree || !std::isfinite(c.turn_deg)) continue;
    if (found) return std::nullopt;  // two captures turned alone: not one capture's fault
    found = c;
  }
  return found;
}

}  // namespace gantrycal::calib
