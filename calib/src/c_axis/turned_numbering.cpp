// A grid board seen turned by a sensor after C: calib/include/gantrycal/calib/c_axis/turned_numbering.h.
#include "gantrycal/calib/c_axis/turned_numbering.h"
#include "gantrycal/calib/angles.h"
#include "gantrycal/calib/common/board_consistency.h"
#include "gantrycal/calib/common/geometry.h"
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/eye_in_hand/rotation.h"

#include "common/text.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

namespace gantrycal::calib {
using detail::num;

std::vector<int> boardQuarterTurns(const Board& board) {
  if (board.pattern == Pattern::charuco || board.pattern == Pattern::asymmetric_circles) return {0};
  if (board.rows == board.cols) return {0, 1, 2, 3};
  return {0, 2};
}

std::vector<int> turnedIds(const Board& board, int quarters) {
  const int n = board.markerCount();
  std::vector<int> ids(static_cast<std::size_t>(std::max(n, 0)));
  const int turns = ((quarters % 4) + 4) % 4;
  for (int i = 0; i < n; ++i) {
    int r = i / board.cols, c = i % board.cols;
    if (board.rows == board.cols) {
      for (int q = 0; q < turns; ++q) {
        const int r2 = c, c2 = board.cols - 1 - r;  // T: a quarter turn (square grids)
        r = r2;
        c = c2;
      }
    } else if (turns == 2) {
      r = board.rows - 1 - r;  // T^2: the half turn
      c = board.cols - 1 - c;
    }
    ids[static_cast<std::size_t>(i)] = board.pattern == Pattern::charuco ? i : r * board.cols + c;
  }
  return ids;
}

namespace {

/// Capture k, read at C `c_deg`, added to its angle's captures (step 1: readings within
/// `same_angle_deg`, modulo 360, are one angle; a new one after the others); its index.
std::size_t addToAngle(std::vector<TurnedAngle>& angles, int k, double c_deg, double same_angle_deg) {
  std::size_t g = 0;
  while (g < angles.size() && !(std::abs(std::remainder(angles[g].c_deg - c_deg, 360.0)) <= same_angle_deg)) ++g;
  if (g == angles.size()) {
    angles.push_back({});
    angles.back().c_deg = c_deg;
  }
  angles[g].captures.push_back(k);
  return g;
}

}  // namespace

TurnedNumberingForecast forecastTurnedNumbering(const std::vector<double>& capture_c_deg,
                                                const std::vector<Eigen::Vector3d>& robot_mm,
                                                const TurnedNumberingOptions& options) {
  TurnedNumberingForecast out;
  const std::size_t n = std::min(capture_c_deg.size(), robot_mm.size());
  // Step 1's angles.
  for (std::size_t k = 0; k < n; ++k) {
    addToAngle(out.angles, static_cast<int>(k), capture_c_deg[k], options.same_angle_deg);
  }
  // Step 3's moves per angle (for every angle, whatever step 2 finds): the longest across Z, and
  // whether two span 30 to 150 deg.
  std::vector<char> spans(out.angles.size(), 0);
  out.longest_move_mm.assign(out.angles.size(), 0.0);
  for (std::size_t g = 0; g < out.angles.size(); ++g) {
    const std::vector<int>& at = out.angles[g].captures;
    std::vector<double> directions;
    for (std::size_t i = 0; i < at.size(); ++i) {
      for (std::size_t j = i + 1; j < at.size(); ++j) {
        const Eigen::Vector2d m =
            (robot_mm[static_cast<std::size_t>(at[i])] - robot_mm[static_cast<std::size_t>(at[j])]).head<2>();
        if (m.norm() < options.min_move_mm) continue;
        out.longest_move_mm[g] = std::max(out.longest_move_mm[g], m.norm());
        directions.push_back(std::atan2(m.y(), m.x()));
      }
    }
    for (std::size_t i = 0; i < directions.size() && !spans[g]; ++i) {
      for (std::size_t j = i + 1; j < directions.size(); ++j) {
        const double apart = std::abs(std::remainder(directions[i] - directions[j], 2.0 * kPi)) * kDegPerRad;
        if (apart >= 30.0 && apart <= 150.0) spans[g] = 1;
      }
    }
  }
  if (out.angles.size() < 2) return out;  // nothing turned
  // Step 2's angle: the most captures (3 or more) not on one line, the first of equals.
  std::vector<std::size_t> order(out.angles.size());
  for (std::size_t g = 0; g < order.size(); ++g) order[g] = g;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return out.angles[a].captures.size() > out.angles[b].captures.size();
  });
  for (const std::size_t g : order) {
    if (out.angles[g].captures.size() < 3) break;
    std::vector<Eigen::Vector3d> positions;
    for (const int k : out.angles[g].captures) positions.push_back(robot_mm[static_cast<std::size_t>(k)]);
    if (!(spreadCondition(positions) < 1e3)) continue;
    out.rotation_angle = static_cast<int>(g);
    break;
  }
  if (out.rotation_angle < 0) {
    out.reason = TurnedNumberingReason::no_rotation;
    return out;
  }
  // Step 4 refuses an angle without a move first (in order: the first capture's angle leads).
  const auto rotation_angle = static_cast<std::size_t>(out.rotation_angle);
  for (std::size_t g = 0; g < out.angles.size(); ++g) {
    if (g == rotation_angle || out.longest_move_mm[g] >= options.min_move_mm) continue;
    out.reason = TurnedNumberingReason::no_move_at_angle;
    out.angle = static_cast<int>(g);
    return out;
  }
  // The one direction of C (oneDirectionOfC, directionConfirmed) with each turn as its reading.
  const double c_rot = out.angles[rotation_angle].c_deg;
  std::vector<std::size_t> telling;
  for (std::size_t g = 0; g < out.angles.size(); ++g) {
    if (g == rotation_angle) continue;
    const double reading = std::remainder(out.angles[g].c_deg - c_rot, 360.0);
    const double tolerance = options.min_turn_agreement_deg + 0.2 * std::abs(reading);
    if (!(std::abs(std::remainder(2.0 * reading, 360.0)) <= tolerance)) telling.push_back(g);
  }
  if (telling.size() == 1 && !spans[telling.front()]) {
    const std::size_t g = telling.front();
    const double reading = std::remainder(out.angles[g].c_deg - c_rot, 360.0);
    const double tolerance = options.min_turn_agreement_deg + 0.2 * std::abs(reading);
    if (std::abs(std::remainder(2.0 * reading + 180.0, 360.0)) <= tolerance) {
      out.reason = TurnedNumberingReason::direction_unconfirmed;
      out.angle = static_cast<int>(g);
    }
  }
  return out;
}

SensorAfterCProblem renumbered(const SensorAfterCProblem& problem, const Board& board, const std::vector<int>& quarters) {
  SensorAfterCProblem out = problem;
  std::map<int, std::vector<int>> maps;
  for (MarkerObservation& o : out.hand_eye.observations) {
    const auto k = static_cast<std::size_t>(o.capture);
    const int q = k < quarters.size() ? quarters[k] : 0;
    if (q == 0) continue;
    auto it = maps.find(q);
    if (it == maps.end()) it = maps.emplace(q, turnedIds(board, q)).first;
    if (o.marker >= 0 && o.marker < static_cast<int>(it->second.size())) o.marker = it->second[static_cast<std::size_t>(o.marker)];
  }
  return out;
}

namespace {

/// A capture's markers, ids as it numbered them.
struct View {
  std::vector<int> ids;
  std::vector<Eigen::Vector3d> sensor_mm;
  std::vector<double> weights;
};

/// The board's frame in the sensor frame (columns: along a row, along a column, the normal) from
/// a view's markers with their ids mapped by `map`; nullopt when its axes are not determined.
std::optional<Eigen::Matrix3d> boardFrame(const Board& board, const View& view, const std::vector<int>& map) {
  std::vector<BoardMarkerPosition> positions;
  for (std::size_t i = 0; i < view.ids.size(); ++i) {
    const int id = view.ids[i];
    if (id < 0 || id >= static_cast<int>(map.size())) continue;
    positions.push_back({board.position(map[static_cast<std::size_t>(id)]), view.sensor_mm[i]});
  }
  const BoardAxes axes = fitBoardAxes(positions);
  if (!axes.ok) return std::nullopt;
  Eigen::Matrix3d f;
  const Eigen::Vector3d x = axes.along_row.normalized();
  const Eigen::Vector3d z = x.cross(axes.along_column).normalized();
  f.col(0) = x;
  f.col(1) = z.cross(x);
  f.col(2) = z;
  return f;
}

double angleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle() * kDegPerRad;
}

/// The names of `captures`, "capture 'a', capture 'b'".
std::string captureNames(const Naming& naming, const std::vector<int>& captures) {
  std::string out;
  for (std::size_t i = 0; i < captures.size(); ++i) out += (i ? ", " : "") + naming.ofCapture(captures[i]);
  return out;
}

/// resolveTurnedNumbering's state through its steps (turned_numbering.h).
struct Resolve {
  Resolve(const SensorAfterCProblem& p, const Board& b, const TurnedNumberingOptions& o, TurnedNumbering& r)
      : problem(p), board(b), options(o), out(r), he(p.hand_eye), n(p.hand_eye.robot_mm.size()) {}
  const SensorAfterCProblem& problem;
  const Board& board;
  const TurnedNumberingOptions& options;
  TurnedNumbering& out;
  const HandEyeProblem& he;
  const std::size_t n;  ///< captures
  std::vector<int> turns;               ///< the board's turns onto itself (quarters)
  std::vector<std::vector<int>> maps;   ///< per quarter turn: turnedIds
  std::vector<View> views;              ///< per capture
  /// Per capture, per quarter turn: its board frame with that numbering.
  std::vector<std::vector<std::optional<Eigen::Matrix3d>>> frames;
  // Step 1
  std::vector<int> angle_of;  ///< per capture: its index into out.angles (-1: no frame)
  std::size_t ref_angle = 0;  ///< the reference capture's angle
  // Step 2
  Eigen::Matrix3d r_ref = Eigen::Matrix3d::Identity();  ///< base_R_sensor at out.rotation_angle
  // Step 3
  std::vector<std::optional<Eigen::Matrix3d>> rot;  ///< per angle: base_R_sensor, once resolved
  std::vector<double> theta;                        ///< per angle: its turn about Z, rad
  std::vector<char> unshared;  ///< per angle: a move across Z whose captures share < 3 markers
  std::vector<char> spans;     ///< per angle: two moves 30 to 150 deg apart in the XY plane
  double c_rot = 0.0;          ///< the rotation angle's reading
  // The one direction of C
  double sign = 1.0;                 ///< 1: as declared, -1: the other way
  std::vector<std::size_t> telling;  ///< the angles whose turn fits one direction only

  bool fail(Status status, TurnedNumberingReason reason, std::string message, std::vector<int> captures = {}) {
    out.status = status;
    out.reason = reason;
    out.message = std::move(message);
    out.concerns.captures = std::move(captures);
    return false;
  }
  /// The reference capture leads its angle; every other angle its first capture.
  std::size_t leaderOf(std::size_t g) const {
    return static_cast<std::size_t>(g == ref_angle ? out.reference_capture : out.angles[g].captures.front());
  }
  /// Capture k's view with step 1's numbering.
  View mapped(std::size_t k) const {
    View v = views[k];
    const std::vector<int>& map = maps[static_cast<std::size_t>(out.quarters[k])];
    for (int& id : v.ids) id = id >= 0 && id < static_cast<int>(map.size()) ? map[static_cast<std::size_t>(id)] : id;
    return v;
  }
  /// Angle g's reading less the rotation angle's, wrapped, deg.
  double readingOf(std::size_t g) const { return std::remainder(out.angles[g].c_deg - c_rot, 360.0); }
};

/// The views and each capture's board frame with each numbering. The first capture numbers the
/// board for the touches; a capture whose markers give no frame cannot be numbered: both refused.
bool viewsAndFrames(Resolve& s) {
  const std::size_t n = s.n;
  s.maps.assign(4, {});
  for (const int q : s.turns) s.maps[static_cast<std::size_t>(q)] = turnedIds(s.board, q);
  s.views.assign(n, {});
  for (const MarkerObservation& o : s.he.observations) {
    if (o.capture < 0 || o.capture >= static_cast<int>(n) || !o.sensor_mm.allFinite()) continue;
    View& v = s.views[static_cast<std::size_t>(o.capture)];
    v.ids.push_back(o.marker);
    v.sensor_mm.push_back(o.sensor_mm);
    v.weights.push_back(o.weight);
  }
  s.frames.assign(n, std::vector<std::optional<Eigen::Matrix3d>>(4));
  for (std::size_t k = 0; k < n; ++k) {
    const View& view = s.views[k];
    if (view.ids.size() >= 3) {
      for (const int q : s.turns) {
        s.frames[k][static_cast<std::size_t>(q)] = boardFrame(s.board, view, s.maps[static_cast<std::size_t>(q)]);
      }
    }
    if (s.frames[k][0] || (k > 0 && view.ids.empty())) continue;
    const std::string seen = std::to_string(view.ids.size()) + " marker" + (view.ids.size() == 1 ? "" : "s") +
                             " with depth" + (view.ids.size() >= 3 ? ", on one line," : "");
    const Naming& naming = s.options.naming;
    return s.fail(Status::insufficient_data, TurnedNumberingReason::capture_unnumbered,
                  k == 0 ? naming.ofCapture(0) + ", the first, numbers the board's markers for the touches, and it "
                               "sees " + seen + ": 3 or more off one line are needed. Capture it again with the board "
                               "in view (or put another capture first)"
                         : naming.ofCapture(static_cast<int>(k)) + " sees " + seen +
                               ": too few to tell which marker is which in a grid turned by C (3 or more off one line "
                               "are needed). Capture it again with the board in view, or leave it out",
                  {static_cast<int>(k)});
  }
  s.out.reference_capture = 0;
  return true;
}

/// Step 1: the angles, and each capture's numbering against its angle's first.
bool numberWithinAngles(Resolve& s) {
  TurnedNumbering& out = s.out;
  const TurnedNumberingOptions& options = s.options;
  s.angle_of.assign(s.n, -1);
  for (std::size_t k = 0; k < s.n; ++k) {
    if (!s.frames[k][0]) continue;
    s.angle_of[k] = static_cast<int>(addToAngle(out.angles, static_cast<int>(k), s.problem.capture_c_deg[k],
                                                options.same_angle_deg));
  }
  s.ref_angle = static_cast<std::size_t>(s.angle_of[static_cast<std::size_t>(out.reference_capture)]);
  for (std::size_t g = 0; g < out.angles.size(); ++g) {
    const std::size_t leader = s.leaderOf(g);
    for (const int k : out.angles[g].captures) {
      if (static_cast<std::size_t>(k) == leader) continue;
      double best = std::numeric_limits<double>::infinity();
      for (const int q : s.turns) {
        const auto& f = s.frames[static_cast<std::size_t>(k)][static_cast<std::size_t>(q)];
        if (!f) continue;
        const double a = angleBetween(*f, *s.frames[leader][0]);
        if (a < best) {
          best = a;
          out.quarters[static_cast<std::size_t>(k)] = q;
        }
      }
      if (!(best <= options.max_misfit_deg)) {
        return s.fail(Status::inconsistent_moves, TurnedNumberingReason::turned_within_angle,
                      options.naming.ofCapture(k) + " sees the board turned or mirrored against " +
                          options.naming.ofCapture(static_cast<int>(leader)) + " at the same C angle (" +
                          num(out.angles[g].c_deg, 2) + " deg): no turn of the board onto itself matches them (the "
                          "nearest " + num(best, 1) + " deg off). The image was flipped (a camera flip setting such "
                          "as ReverseX) or the board moved between them: keep both as they were and capture again",
                      {static_cast<int>(leader), k});
      }
    }
  }
  return true;
}

/// Step 2: base_R_sensor at the angle with the most captures whose moves span two directions
/// (out.rotation_angle stays -1 when none do).
void rotationAtOneAngle(Resolve& s) {
  TurnedNumbering& out = s.out;
  std::vector<std::size_t> order(out.angles.size());
  for (std::size_t g = 0; g < order.size(); ++g) order[g] = g;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return out.angles[a].captures.size() > out.angles[b].captures.size();
  });
  for (const std::size_t g : order) {
    const TurnedAngle& angle = out.angles[g];
    if (angle.captures.size() < 3) break;
    std::vector<Eigen::Vector3d> positions;
    HandEyeProblem sub;
    sub.base_R_tool = s.he.base_R_tool;
    for (const int k : angle.captures) {
      const View v = s.mapped(static_cast<std::size_t>(k));
      const int local = static_cast<int>(sub.robot_mm.size());
      sub.robot_mm.push_back(s.he.robot_mm[static_cast<std::size_t>(k)]);
      positions.push_back(sub.robot_mm.back());
      for (std::size_t i = 0; i < v.ids.size(); ++i) sub.observations.push_back({local, v.ids[i], v.sensor_mm[i], v.weights[i]});
    }
    if (!(spreadCondition(positions) < 1e3)) continue;
    RotationFitOptions rotation_options;
    rotation_options.min_scale_mm = 0.1 * s.options.sensor_sigma_mm;
    const std::optional<RotationFit> fit = fitRotation(sub, indexObservations(sub), rotation_options);
    if (!fit) continue;
    s.r_ref = s.he.base_R_tool * fit->tool_R_sensor;
    out.rotation_angle = static_cast<int>(g);
    return;
  }
}

/// Step 3 at angle g: its base_R_sensor from its moves. Each move's length as seen against the
/// robot's (a move the sensor did not see, or a robot position typed wrong, would give a turn of
/// noise), the pairs' turns against each other.
bool turnOfAngle(Resolve& s, std::size_t g) {
  TurnedNumbering& out = s.out;
  const TurnedNumberingOptions& options = s.options;
  const std::vector<int>& at = out.angles[g].captures;
  std::vector<double> directions;  // of the usable moves in the XY plane, rad
  double sin_sum = 0.0, cos_sum = 0.0, longest = 0.0;
  std::vector<std::pair<double, std::pair<int, int>>> pair_turns;  // rad, the pair
  for (std::size_t i = 0; i < at.size(); ++i) {
    const View a = s.mapped(static_cast<std::size_t>(at[i]));
    for (std::size_t j = i + 1; j < at.size(); ++j) {
      const View b = s.mapped(static_cast<std::size_t>(at[j]));
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      int shared = 0;
      for (std::size_t x = 0; x < a.ids.size(); ++x) {
        const auto it = std::find(b.ids.begin(), b.ids.end(), a.ids[x]);
        if (it == b.ids.end()) continue;
        d += b.sensor_mm[static_cast<std::size_t>(it - b.ids.begin())] - a.sensor_mm[x];
        ++shared;
      }
      const Eigen::Vector3d move =
          -(s.he.robot_mm[static_cast<std::size_t>(at[j])] - s.he.robot_mm[static_cast<std::size_t>(at[i])]);
      if (shared < 3) {
        if (move.head<2>().norm() >= options.min_move_mm) s.unshared[g] = 1;
        continue;
      }
      d /= shared;
      const std::string pair = options.naming.ofCapture(at[i]) + " and " + options.naming.ofCapture(at[j]);
      if (std::abs(d.norm() - move.norm()) > 0.05 * move.norm() + 0.5) {
        return s.fail(Status::inconsistent_moves, TurnedNumberingReason::moves_disagree,
                      "the sensor saw the board move " + num(d.norm(), 1) + " mm between " + pair + " (C " +
                          num(out.angles[g].c_deg, 2) + " deg) while their robot positions are " + num(move.norm(), 1) +
                          " mm apart: one of them is not the position it was captured at (or the board moved)",
                      {at[i], at[j]});
      }
      if (move.head<2>().norm() < options.min_move_mm) continue;
      const Eigen::Vector3d e = s.r_ref * d;  // eye_in_hand/rotation.h (2), at step 2's angle
      const Eigen::Vector2d eh = e.head<2>(), mh = move.head<2>();
      longest = std::max(longest, mh.norm());
      sin_sum += eh.x() * mh.y() - eh.y() * mh.x();
      cos_sum += eh.dot(mh);
      pair_turns.push_back({std::atan2(eh.x() * mh.y() - eh.y() * mh.x(), eh.dot(mh)), {at[i], at[j]}});
      directions.push_back(std::atan2(mh.y(), mh.x()));
    }
  }
  // Two moves 30 to 150 deg apart in the XY plane: two robot positions swapped then turn one
  // pair's move differently from another's, which the pairs' agreement shows (a third position
  // on or near their line would not: the swap then reverses every move alike).
  for (std::size_t i = 0; i < directions.size() && !s.spans[g]; ++i) {
    for (std::size_t j = i + 1; j < directions.size(); ++j) {
      const double apart = std::abs(std::remainder(directions[i] - directions[j], 2.0 * kPi)) * kDegPerRad;
      if (apart >= 30.0 && apart <= 150.0) s.spans[g] = 1;
    }
  }
  if (s.rot[g] || longest < options.min_move_mm) return true;
  s.theta[g] = std::atan2(sin_sum, cos_sum);
  for (const auto& [turn, pair] : pair_turns) {
    if (std::abs(std::remainder(turn - s.theta[g], 2.0 * kPi)) * kDegPerRad <= options.max_pair_spread_deg) continue;
    return s.fail(Status::inconsistent_moves, TurnedNumberingReason::moves_disagree,
                  "the moves at C " + num(out.angles[g].c_deg, 2) + " deg disagree on the sensor's turn: " +
                      options.naming.ofCapture(pair.first) + " to " + options.naming.ofCapture(pair.second) +
                      " shows it turned " + num(turn * kDegPerRad, 1) + " deg about Z, the angle's moves together " +
                      num(s.theta[g] * kDegPerRad, 1) +
                      " deg: a robot position at that angle is not the one it was captured at",
                  {pair.first, pair.second});
  }
  out.angles[g].turn_deg = s.theta[g] * kDegPerRad;
  out.angles[g].resolved = true;
  s.rot[g] = Eigen::Matrix3d(Eigen::AngleAxisd(s.theta[g], Eigen::Vector3d::UnitZ())) * s.r_ref;
  return true;
}

/// Step 3 at every angle, the rotation angle's from step 2.
bool turnsOfAngles(Resolve& s) {
  const std::size_t angles = s.out.angles.size();
  s.rot.assign(angles, std::nullopt);
  s.theta.assign(angles, 0.0);
  s.unshared.assign(angles, 0);
  s.spans.assign(angles, 0);
  const auto rotation_angle = static_cast<std::size_t>(s.out.rotation_angle);
  s.rot[rotation_angle] = s.r_ref;
  s.out.angles[rotation_angle].resolved = true;
  s.c_rot = s.out.angles[rotation_angle].c_deg;
  for (std::size_t g = 0; g < angles; ++g) {
    if (!turnOfAngle(s, g)) return false;
  }
  return true;
}

/// One direction of C for every angle: the turns against the readings (wrapped) either way, the
/// one most angles follow kept (the encoder's scale within 20 %); each angle within
/// min_turn_agreement_deg + 20 % of its reading's turn.
bool oneDirectionOfC(Resolve& s) {
  const TurnedNumbering& out = s.out;
  const TurnedNumberingOptions& options = s.options;
  const auto rotation_angle = static_cast<std::size_t>(out.rotation_angle);
  auto offOf = [&](std::size_t g, double sign) {
    return std::abs(std::remainder(s.theta[g] * kDegPerRad - sign * s.readingOf(g), 360.0));
  };
  auto within = [&](std::size_t g, double sign) {
    return offOf(g, sign) <= options.min_turn_agreement_deg + 0.2 * std::abs(s.readingOf(g));
  };
  std::vector<std::size_t> fits[2];  // per direction (as declared, the other way): the angles within
  int turned = 0;
  for (std::size_t g = 0; g < out.angles.size(); ++g) {
    if (g == rotation_angle || !s.rot[g]) continue;
    ++turned;
    if (within(g, 1.0)) fits[0].push_back(g);
    if (within(g, -1.0)) fits[1].push_back(g);
    if (within(g, 1.0) != within(g, -1.0)) s.telling.push_back(g);
  }
  // The direction most angles follow.
  const int w = fits[1].size() > fits[0].size() ? 1 : 0;
  s.sign = w == 0 ? 1.0 : -1.0;
  const double sign = s.sign;
  if (static_cast<int>(fits[w].size()) >= turned) return true;
  std::vector<std::size_t> off;
  for (std::size_t g = 0; g < out.angles.size(); ++g) {
    if (g == rotation_angle || !s.rot[g]) continue;
    // Either way as many angles fit: every angle off in one of them is a suspect.
    if (!within(g, sign) || (fits[0].size() == fits[1].size() && !within(g, -sign))) off.push_back(g);
  }
  std::string which, seen_turns;
  std::vector<int> concerned;
  for (std::size_t i = 0; i < off.size(); ++i) {
    const TurnedAngle& a = out.angles[off[i]];
    which += (i ? (i + 1 == off.size() ? " and " : ", ") : "") + std::string("C ") + num(a.c_deg, 2) + " deg (" +
             captureNames(options.naming, a.captures) + ")";
    seen_turns += (i ? (i + 1 == off.size() ? " and " : ", ") : "") + num(s.theta[off[i]] * kDegPerRad, 1) +
                  " deg (C turned " + num(s.readingOf(off[i]), 2) + ")";
    concerned.insert(concerned.end(), a.captures.begin(), a.captures.end());
  }
  const bool ambiguous = fits[0].size() == fits[1].size();
  return s.fail(Status::inconsistent_moves, TurnedNumberingReason::moves_disagree,
                "the moves at " + which + " show the sensor turned about Z from C " + num(s.c_rot, 2) + " deg by " +
                    seen_turns +
                    (ambiguous ? ", and no one way of counting C fits every angle's moves"
                               : std::string(" while the other angles' moves show C counted ") +
                                     (sign > 0 ? "as declared" : "the other way")) +
                    ": the robot positions at " +
                    (off.size() == 1 ? "that angle are" : ambiguous ? "one of these angles are" : "these angles are") +
                    " not the ones they were captured at (X and Y swapped, an axis's sign, two positions swapped), or "
                    "the C angle is not",
                concerned);
}

/// Step 4's refusal of an angle whose turn its moves do not tell.
bool unresolved(Resolve& s, std::size_t g) {
  const TurnedAngle& angle = s.out.angles[g];
  const Naming& naming = s.options.naming;
  const std::string looks_alike =
      std::string(s.board.pattern == Pattern::chessboard ? "a chessboard's corners" : "a circle grid's circles") +
      " lie the same way turned 180 deg" + (s.board.rows == s.board.cols ? " (or 90 deg: it is square)" : "");
  const std::string where = "the captures at C " + num(angle.c_deg, 2) + " deg (" + captureNames(naming, angle.captures) + ")";
  if (s.unshared[g]) {
    return s.fail(Status::insufficient_data, TurnedNumberingReason::no_move_at_angle,
                  where + " share fewer than 3 markers across their moves: " + looks_alike +
                      ", so which marker is which in a view turned by C is told only by a move at that angle with the "
                      "board in view at both ends. Move less, so that the board stays in view, or use a ChArUco board",
                  angle.captures);
  }
  return s.fail(Status::insufficient_data, TurnedNumberingReason::no_move_at_angle,
                where + " have no robot move of " + num(s.options.min_move_mm, 0) + " mm or more in the XY plane between "
                    "them: " + looks_alike + ", so which marker is which in a view turned by C is told only by a move "
                    "at that angle. Capture the board at C " + num(angle.c_deg, 2) +
                    " deg at a second robot position moved in X or Y, or use a ChArUco board (its markers carry their ids)",
                angle.captures);
}

/// Which way C turns, told by one angle alone whose moves cannot show two robot positions
/// swapped: a swap there turns its moves round (theta + 180 deg), and when that fits C counted
/// the other way (near a quarter turn), the numbering half a turn off fits it too.
bool directionConfirmed(Resolve& s) {
  if (s.telling.size() != 1 || s.spans[s.telling.front()]) return true;
  const std::size_t g = s.telling.front();
  const double flipped = std::abs(std::remainder(s.theta[g] * kDegPerRad + 180.0 + s.sign * s.readingOf(g), 360.0));
  if (!(flipped <= s.options.min_turn_agreement_deg + 0.2 * std::abs(s.readingOf(g)))) return true;
  const TurnedAngle& angle = s.out.angles[g];
  return s.fail(Status::insufficient_data, TurnedNumberingReason::direction_unconfirmed,
                "which way C turns the sensor rests on the moves at C " + num(angle.c_deg, 2) + " deg alone (" +
                    captureNames(s.options.naming, angle.captures) +
                    "), whose robot positions lie on one line: two of them swapped would turn that round unseen "
                    "(with a grid board the numbering half a turn off fits it). Capture the board at C " +
                    num(angle.c_deg, 2) + " deg at a robot position off that line, or at another C angle (with a "
                    "move there) whose turn tells the direction (e.g. 45 or 270 deg with 0 and 90), or use a ChArUco board",
                angle.captures);
}

/// Step 4: each angle's numbering, the board put where the reference capture saw it.
bool numberEachAngle(Resolve& s) {
  TurnedNumbering& out = s.out;
  if (!s.rot[s.ref_angle]) return unresolved(s, s.ref_angle);
  for (std::size_t g = 0; g < out.angles.size(); ++g) {
    if (!s.rot[g]) return unresolved(s, g);
  }
  if (!directionConfirmed(s)) return false;
  const Eigen::Matrix3d reference = *s.rot[s.ref_angle] * *s.frames[static_cast<std::size_t>(out.reference_capture)][0];
  for (std::size_t g = 0; g < out.angles.size(); ++g) {
    if (g == s.ref_angle) continue;
    TurnedAngle& angle = out.angles[g];
    const std::size_t leader = s.leaderOf(g);
    double best = std::numeric_limits<double>::infinity(), next = std::numeric_limits<double>::infinity();
    for (const int q : s.turns) {
      const auto& f = s.frames[leader][static_cast<std::size_t>(q)];
      if (!f) continue;
      const double a = angleBetween(*s.rot[g] * *f, reference);
      if (a < best) {
        next = best;
        best = a;
        angle.quarters = q;
      } else if (a < next) {
        next = a;
      }
    }
    angle.misfit_deg = best;
    angle.next_misfit_deg = next;
    if (!(best <= s.options.max_misfit_deg)) {
      return s.fail(Status::inconsistent_moves, TurnedNumberingReason::no_numbering_fits,
                    "the captures at C " + num(angle.c_deg, 2) + " deg (" + captureNames(s.options.naming, angle.captures) +
                        ") see the board " + num(best, 1) + " deg or more turned from where their moves (the sensor "
                        "turned " + num(angle.turn_deg, 1) + " deg about Z from C " + num(s.c_rot, 2) + " deg) and " +
                        s.options.naming.ofCapture(out.reference_capture) +
                        " put it, however its markers are numbered: a robot position of these captures is not the one "
                        "they were taken at, or the board moved between them and the others",
                    angle.captures);
    }
    for (const int k : angle.captures) {
      int& q = out.quarters[static_cast<std::size_t>(k)];
      q = (q + angle.quarters) % 4;
    }
  }
  return true;
}

}  // namespace

TurnedNumbering resolveTurnedNumbering(const SensorAfterCProblem& problem, const Board& board,
                                       const TurnedNumberingOptions& options) {
  TurnedNumbering out;
  Resolve s(problem, board, options, out);
  out.quarters.assign(s.n, 0);
  if (problem.capture_c_deg.size() != s.n) {
    s.fail(Status::invalid_input, TurnedNumberingReason::invalid_input, "one C angle per capture is needed");
    return out;
  }
  if (board.pattern == Pattern::asymmetric_circles) {
    s.fail(Status::invalid_input, TurnedNumberingReason::invalid_input,
           "an asymmetric circle grid turned by C is not numbered the same way in every view: use a ChArUco "
           "board, a chessboard or a symmetric circle grid");
    return out;
  }
  s.turns = boardQuarterTurns(board);
  if (s.turns.size() == 1) return out;
  if (!viewsAndFrames(s) || !numberWithinAngles(s)) return out;
  rotationAtOneAngle(s);
  if (out.angles.size() < 2) return out;  // nothing turned (the after-C solve refuses one angle)
  if (out.rotation_angle < 0) {
    s.fail(Status::degenerate_motion, TurnedNumberingReason::no_rotation,
           "no C angle has captures moved in two non-parallel directions: at one C angle at least, capture "
           "the board at three or more robot positions spanning two directions (as without a C axis), then "
           "turn C for the other captures");
    return out;
  }
  if (!turnsOfAngles(s) || !oneDirectionOfC(s)) return out;
  numberEachAngle(s);
  return out;
}

}  // namespace gantrycal::calib
