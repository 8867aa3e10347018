#include <gantrycal/pipeline/diagnosis.h>

#include <gantrycal/calib/angles.h>

#include <gantrycal/calib/eye_in_hand/residuals.h>
#include <gantrycal/calib/eye_in_hand/sensor_scale.h>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <optional>

namespace gantrycal::pipeline {
namespace {

using Grid = std::pair<int, int>;  // row, col

double pitchMm(const Board& board) { return board.pattern == Pattern::charuco ? board.square_mm : board.spacing_mm; }

std::string markerText(const Board& board, int id) {
  return id >= 0 && id < board.markerCount() ? board.marker(id).toString() : std::to_string(id);
}

/// Every marker's predicted base position under `result` (markers the sensor sees).
std::map<int, Eigen::Vector3d> predictAll(const calib::HandEyeProblem& given, const calib::SolveResult& result) {
  const calib::HandEyeProblem problem =
      result.sensor_correction.applied ? calib::correctSensorPoints(given, result.sensor_correction.matrix) : given;
  const calib::ObservationIndex index = calib::indexObservations(problem);
  std::vector<char> use(problem.observations.size(), 1);
  for (const auto& o : result.outlier_observations) use[static_cast<std::size_t>(o.observation)] = 0;
  std::map<int, Eigen::Vector3d> base;
  for (const calib::MarkerTrack& track : index.tracks) {
    const calib::BasePrediction p =
        calib::predictBasePosition(problem, index, track.marker, result.rotation, result.translation_mm, use);
    if (p.captures > 0) base[track.marker] = p.base_mm;
  }
  return base;
}

/// The marker whose predicted position is nearest to `touched`, when it is clearly that one:
/// within 0.3 pitch, and the declared marker at least 3x farther.
struct Nearest {
  int marker = -1;
  double distance_mm = 0.0;
};
std::optional<Nearest> nearestMarker(const std::map<int, Eigen::Vector3d>& base, const Board& board, int declared,
                                     const Eigen::Vector3d& touched) {
  Nearest best;
  double best_d = INFINITY;
  for (const auto& [id, p] : base) {
    const double d = (p - touched).norm();
    if (d < best_d) {
      best_d = d;
      best.marker = id;
    }
  }
  if (best.marker < 0 || best.marker == declared || !(best_d < 0.3 * pitchMm(board))) return std::nullopt;
  const auto at = base.find(declared);
  if (at != base.end() && (at->second - touched).norm() < 3.0 * best_d) return std::nullopt;
  best.distance_mm = best_d;
  return best;
}

Grid gridOf(const Board& board, int id) { return {id / std::max(board.cols, 1), id % std::max(board.cols, 1)}; }

std::optional<int> idOf(const Board& board, Grid g) {
  if (g.first < 0 || g.second < 0 || g.first >= board.rows || g.second >= board.cols) return std::nullopt;
  return g.first * board.cols + g.second;
}

std::string touchName(const calib::Naming& naming, bool check, int index) {
  return check ? naming.ofCheck(index) : naming.ofContact(index);
}

/// What the touches' test needs of either mounting's problem and result.
struct TouchesSolved {
  const std::vector<calib::TouchedMarker>& contacts;
  const std::vector<calib::TouchedMarker>& checks;
  const std::vector<int>& outlier_contacts;   ///< indices into contacts
  const std::vector<calib::CheckResult>& check_rows;  ///< .check indexes checks
  const std::optional<calib::CheckGate>& check_gate;
};

/// A touch whose error sits in one of its three numbers as the user typed them (the controller's
/// axes, robot_axes undone) while the other two agree with where the calibration puts its marker:
/// a mistyped number, at any size. "checks[0] (dataset.yaml:42): its x reads 3353.021 where the
/// calibration puts marker [0, 5] at x 335.302 (y and z agree within 0.08 mm): a mistyped number".
std::optional<std::string> mistypedCoordinate(const Dataset& ds, bool check, int index, const std::string& name,
                                              const Eigen::Vector3d& predicted_base, const calib::TouchedMarker& touch,
                                              const char* by = "the calibration puts") {
  // A touch the C axis moved (or several combined) no longer holds the numbers as written.
  const std::vector<TouchEntry>& as_listed = check ? ds.checks : ds.contacts;
  if (index >= 0 && static_cast<std::size_t>(index) < as_listed.size() &&
      as_listed[static_cast<std::size_t>(index)].c_corrected) {
    return std::nullopt;
  }
  const Eigen::Vector3d written = ds.robot_axes.toController(touch.base_mm);
  const Eigen::Vector3d expected = ds.robot_axes.toController(predicted_base);
  const Eigen::Vector3d error = written - expected;
  Eigen::Index axis = 0;
  const double off = error.cwiseAbs().maxCoeff(&axis);
  double others = 0.0;
  for (Eigen::Index i = 0; i < 3; ++i) others = std::max(others, i == axis ? 0.0 : std::abs(error(i)));
  // Beyond any touch's error on one number, the other two within a touch's.
  if (!(off > 1.0) || !(others <= 1.0)) return std::nullopt;
  const char* names[] = {"x", "y", "z"};
  const char* n = names[axis];
  const auto& entries = check ? ds.checks : ds.contacts;
  const bool listed = index >= 0 && static_cast<std::size_t>(index) < entries.size() &&
                      entries[static_cast<std::size_t>(index)].line > 0 && !ds.file.empty();
  const std::string where =
      listed ? fmt::format(" ({}:{})", ds.file.filename().string(), entries[static_cast<std::size_t>(index)].line)
             : std::string();
  // A decimal point one place off reads 10x (or 0.1x) the value: say so.
  const double ratio = std::abs(expected(axis)) > 1.0 ? written(axis) / expected(axis) : 0.0;
  const bool decimal = std::abs(ratio / 10.0 - 1.0) < 0.01 || std::abs(ratio * 10.0 - 1.0) < 0.01 ||
                       std::abs(ratio / 100.0 - 1.0) < 0.01 || std::abs(ratio * 100.0 - 1.0) < 0.01;
  std::string other_axes;
  for (Eigen::Index i = 0; i < 3; ++i) {
    if (i != axis) other_axes += std::string(other_axes.empty() ? "" : " and ") + names[i];
  }
  // A decimal point off, or more than a tip can miss its marker by (10 mm), is a typo; a few mm
  // along one axis may as well be a touch beside the marker (or a tip not seated on the board).
  const bool typo = decimal || off >= 10.0;
  return fmt::format("{}{}: its {} reads {:.3f} where {} marker {} at {} {:.3f} ({} agree within "
                     "{:.2f} mm): {}; {}",
                     name, where, n, written(axis), by, markerText(ds.board, touch.marker), n, expected(axis), other_axes,
                     others,
                     decimal ? "a mistyped number (the decimal point is off)"
                     : typo  ? "a mistyped number"
                             : fmt::format("off by {:.2f} mm along {} alone: a mistyped number, or the tip touched beside (or above) "
                                           "the marker",
                                           error(axis), n),
                     typo ? fmt::format("read the {} position off the controller again", check ? "check's" : "contact's")
                          : "touch it again and read the position off the controller");
}

/// The one contact the translation rests on, mistyped: every check is off by the same vector
/// (they agree with each other, within 3 x their expected error), and that vector sits in one of
/// the contact's numbers (mistypedCoordinate). Asked when most checks are off.
std::optional<std::string> loneContactMistyped(const Dataset& ds, const calib::HandEyeProblem& problem,
                                               const calib::SolveResult& result, const calib::Naming& naming) {
  if (problem.checks.size() < 3 || problem.contacts.size() != result.outlier_contacts.size() + 1) return std::nullopt;
  int lone = 0;
  while (std::find(result.outlier_contacts.begin(), result.outlier_contacts.end(), lone) != result.outlier_contacts.end()) {
    ++lone;
  }
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  double expected = 0.0;
  int seen = 0;
  for (const calib::CheckResult& c : result.checks) {
    if (c.captures == 0) continue;
    shift += c.predicted_mm - c.measured_mm;
    expected += c.expected_error_mm;
    ++seen;
  }
  if (seen < 3) return std::nullopt;
  shift /= seen;
  expected /= seen;
  double rss = 0.0;
  for (const calib::CheckResult& c : result.checks) {
    if (c.captures > 0) rss += (c.predicted_mm - c.measured_mm - shift).squaredNorm();
  }
  if (!(std::sqrt(rss / seen) <= std::max(3.0 * expected, 0.3))) return std::nullopt;
  const calib::TouchedMarker& contact = problem.contacts[static_cast<std::size_t>(lone)];
  const auto typo = mistypedCoordinate(ds, false, lone, naming.ofContact(lone), contact.base_mm - shift, contact,
                                       "the checks put");
  if (!typo) return std::nullopt;
  return fmt::format("the checks agree with each other and are all off by [{:.2f}, {:.2f}, {:.2f}] mm: the "
                     "translation rests on {} alone. {}",
                     shift.x(), shift.y(), shift.z(), naming.ofContact(lone), *typo);
}

/// Each contact left out, and each check off when only a few are, that lies on another marker
/// than it names (`base`: every marker's predicted position): "checks[3] was touched 0.04 mm
/// from where marker [3, 5] is, not [3, 4]: write [3, 5]"; or whose one number is mistyped
/// (mistypedCoordinate).
void nameTouchedMarkers(const Dataset& ds, const std::map<int, Eigen::Vector3d>& base, const calib::Naming& naming,
                        const TouchesSolved& t, std::vector<std::string>& findings) {
  const Board& board = ds.board;
  auto name = [&](bool check, int index, const calib::TouchedMarker& touch) {
    if (const auto n = nearestMarker(base, board, touch.marker, touch.base_mm)) {
      findings.push_back(fmt::format("{} was touched {:.2f} mm from where marker {} is, not {}: write {}",
                                     touchName(naming, check, index), n->distance_mm, markerText(board, n->marker),
                                     markerText(board, touch.marker), markerText(board, n->marker)));
      return;
    }
    const auto predicted = base.find(touch.marker);
    if (predicted == base.end()) return;
    if (auto typo = mistypedCoordinate(ds, check, index, touchName(naming, check, index), predicted->second, touch)) {
      findings.push_back(std::move(*typo));
    }
  };
  for (const int c : t.outlier_contacts) name(false, c, t.contacts[static_cast<std::size_t>(c)]);
  if (t.check_gate && t.check_gate->verdict == calib::CheckVerdict::few_checks_off) {
    for (const int row : t.check_gate->off) {
      const int c = t.check_rows[static_cast<std::size_t>(row)].check;
      name(true, c, t.checks[static_cast<std::size_t>(c)]);
    }
  }
}

/// The board's symmetries a user's numbering can fall into, and the touch frame each one also
/// is: touches recorded in a frame other than the robot positions' lie on the board's markers
/// renumbered by the same symmetry (a reflection or a turn in the board's plane), so the two
/// causes fit the data alike and only where the sensor then sits tells them apart.
struct Symmetry {
  const char* what;
  const char* frame;  ///< the touch frame that looks the same
  std::function<Grid(Grid)> map;
};
std::vector<Symmetry> symmetries(const Board& board) {
  const int rows = board.rows, cols = board.cols;
  std::vector<Symmetry> s{
      {"their rows are counted from the bottom ([r, c] -> [rows - 1 - r, c])",
       "a frame mirrored against the robot positions' (one axis in the board's plane counting the other way)",
       [rows](Grid g) { return Grid{rows - 1 - g.first, g.second}; }},
      {"their columns are counted from the right ([r, c] -> [r, cols - 1 - c])",
       "a frame mirrored against the robot positions' (one axis in the board's plane counting the other way)",
       [cols](Grid g) { return Grid{g.first, cols - 1 - g.second}; }},
      {"the board is read turned 180 deg ([r, c] -> [rows - 1 - r, cols - 1 - c])",
       "a frame turned 180 deg about Z against the robot positions' (a user or work frame)",
       [rows, cols](Grid g) { return Grid{rows - 1 - g.first, cols - 1 - g.second}; }},
  };
  if (rows == cols) {
    s.push_back({"their rows and columns are swapped ([r, c] -> [c, r])",
                 "a frame with X and Y exchanged against the robot positions'",
                 [](Grid g) { return Grid{g.second, g.first}; }});
  }
  return s;
}

bool clean(const calib::SolveResult& r) {
  return r.ok() && r.outlier_contacts.empty() && !r.best_effort &&
         std::none_of(r.warnings.begin(), r.warnings.end(),
                      [](const calib::Warning& w) { return w.kind == calib::WarningKind::checks_accepted; });
}

/// The touches' markers mapped by `sym` (checks too when `with_checks`); nullopt when a mapped
/// marker is off the board.
std::optional<calib::HandEyeProblem> remapped(const calib::HandEyeProblem& problem, const Board& board,
                                              const Symmetry& sym, bool with_checks) {
  calib::HandEyeProblem p = problem;
  auto map = [&](std::vector<calib::TouchedMarker>& touches) {
    for (auto& t : touches) {
      const auto id = idOf(board, sym.map(gridOf(board, t.marker)));
      if (!id) return false;
      t.marker = *id;
    }
    return true;
  };
  if (!map(p.contacts)) return std::nullopt;
  if (with_checks && !map(p.checks)) return std::nullopt;
  return p;
}

}  // namespace

std::vector<std::string> diagnoseTouches(const Dataset& ds, const calib::HandEyeProblem& problem,
                                         const calib::SolveOptions& options, const calib::SolveResult& result) {
  std::vector<std::string> findings;
  const Board& board = ds.board;
  if (board.rows < 1 || board.cols < 1 || result.axes_compensated) return findings;
  const calib::Naming& naming = options.naming;
  const bool gate_failed = result.check_gate && !result.check_gate->pass();
  const bool no_consensus = result.status == calib::Status::no_contact_consensus;
  const bool has_solution = result.ok() || result.status == calib::Status::checks_disagree;
  if (!gate_failed && !no_consensus && result.outlier_contacts.empty()) return findings;
  // A hypothesis explains the data only when the solve under it succeeds without help.
  calib::SolveOptions strict = options;
  strict.accept_best_effort = false;
  strict.accept_check_failures = false;

  // 1. Two captures' robot positions swapped: with three captures of two equal, orthogonal moves
  //    the moves alone cannot show it (a 180 deg turn of the sensor fits them too), the contacts can.
  if (problem.contacts.size() >= 2 && (no_consensus || result.outlier_contacts.size() >= 2 || gate_failed)) {
    const int n = static_cast<int>(problem.robot_mm.size());
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b) {
        calib::HandEyeProblem p = problem;
        std::swap(p.robot_mm[static_cast<std::size_t>(a)], p.robot_mm[static_cast<std::size_t>(b)]);
        if (!clean(calib::solveHandEye(p, strict))) continue;
        findings.push_back(fmt::format(
            "the robot positions of {} and {} look swapped: exchanged, every contact agrees; exchange their robot "
            "positions in the dataset",
            naming.ofCapture(a), naming.ofCapture(b)));
        return findings;
      }
    }
  }
  // 2. Symmetries: do the touches agree when numbered another way?
  const bool testable = problem.contacts.size() >= 2 || !problem.checks.empty();
  if (testable && (no_consensus || gate_failed || result.outlier_contacts.size() >= 2)) {
    for (const Symmetry& sym : symmetries(board)) {
      for (const bool with_checks : {false, true}) {
        if (with_checks && problem.checks.empty()) continue;
        const auto p = remapped(problem, board, sym, with_checks);
        if (!p) continue;
        const calib::SolveResult r = calib::solveHandEye(*p, strict);
        if (!clean(r)) continue;
        const Eigen::Vector3d& t = r.translation_mm;
        findings.push_back(fmt::format(
            "the {} agree when {}: either they were numbered so (markers are [row, col] as the first capture's image "
            "shows them, [0, 0] top left, columns to the right, rows downwards: run `gantrycal inspect` and renumber "
            "them), or the touches were recorded in {}: record every position in one frame. "
            "Renumbered, the sensor's origin would sit at [{:.1f}, {:.1f}, {:.1f}] mm from the TCP (tool frame, "
            "{:.0f} mm away): if the sensor is not mounted there, it is the touches' frame, and renumbering would "
            "give a wrong calibration",
            with_checks ? "contacts and checks" : "contacts", sym.what, sym.frame, t.x(), t.y(), t.z(), t.norm()));
        return findings;
      }
    }
  }
  if (!has_solution) return findings;

  const auto base = predictAll(problem, result);
  // 3. Every check on the same neighbour of the marker it names: the contacts are numbered off.
  if (gate_failed && result.check_gate->verdict == calib::CheckVerdict::most_checks_off && problem.checks.size() >= 3) {
    std::map<Grid, int> shifts;
    int evaluated = 0;
    for (const auto& c : problem.checks) {
      ++evaluated;
      const auto n = nearestMarker(base, board, c.marker, c.base_mm);
      if (!n) continue;
      const Grid a = gridOf(board, c.marker), b = gridOf(board, n->marker);
      ++shifts[{b.first - a.first, b.second - a.second}];
    }
    const auto top = std::max_element(shifts.begin(), shifts.end(),
                                      [](const auto& x, const auto& y) { return x.second < y.second; });
    if (top != shifts.end() && 5 * top->second >= 3 * evaluated) {
      const Grid d = top->first;
      std::string contacts;
      for (std::size_t i = 0; i < problem.contacts.size(); ++i) {
        if (std::find(result.outlier_contacts.begin(), result.outlier_contacts.end(), static_cast<int>(i)) !=
            result.outlier_contacts.end()) {
          continue;
        }
        const Grid g = gridOf(board, problem.contacts[i].marker);
        const auto real = idOf(board, {g.first - d.first, g.second - d.second});
        contacts += fmt::format("{}{} names {}{}", contacts.empty() ? "" : ", ", naming.ofContact(static_cast<int>(i)),
                                markerText(board, problem.contacts[i].marker),
                                real ? ": touched at " + markerText(board, *real) + "?" : "");
      }
      findings.push_back(fmt::format(
          "{} of {} checks lie on the marker {} row(s) and {} column(s) from the one they name: the checks agree with "
          "each other, so the contacts' indices are off by that ({})",
          top->second, evaluated, d.first, d.second, contacts));
    }
  }
  // 4. The one contact the translation rests on mistyped.
  if (gate_failed && result.check_gate->verdict == calib::CheckVerdict::most_checks_off) {
    if (auto lone = loneContactMistyped(ds, problem, result, naming)) {
      findings.push_back(std::move(*lone));
      return findings;
    }
  }
  // 5. Single touches on another marker than they name.
  nameTouchedMarkers(ds, base, naming, {problem.contacts, problem.checks, result.outlier_contacts, result.checks,
                                           result.check_gate},
                     findings);
  return findings;
}

std::optional<std::string> checksInAnotherFrame(const calib::Calibration& result,
                                                const std::vector<calib::TouchedMarker>& contacts,
                                                const calib::Naming& naming) {
  if (!result.check_gate || result.check_gate->verdict != calib::CheckVerdict::most_checks_off) return std::nullopt;
  std::vector<const calib::CheckResult*> seen;
  double expected = 0.0;
  for (const calib::CheckResult& c : result.checks) {
    if (c.captures == 0) continue;
    seen.push_back(&c);
    expected += c.expected_error_mm;
  }
  if (seen.size() < 3) return std::nullopt;
  expected /= static_cast<double>(seen.size());
  Eigen::Matrix3Xd touched(3, static_cast<Eigen::Index>(seen.size())), predicted(3, touched.cols());
  for (std::size_t i = 0; i < seen.size(); ++i) {
    touched.col(static_cast<Eigen::Index>(i)) = seen[i]->measured_mm;
    predicted.col(static_cast<Eigen::Index>(i)) = seen[i]->predicted_mm;
  }
  // Checks on one line leave the turn about it open: a shift alone then.
  Eigen::Matrix3Xd centred = touched.colwise() - touched.rowwise().mean();
  const Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(centred);
  const bool spread = svd.singularValues()(1) > 1e-3 * svd.singularValues()(0);
  Eigen::Matrix4d fit = Eigen::Matrix4d::Identity();
  if (spread) {
    fit = Eigen::umeyama(touched, predicted, false);
  } else {
    fit.block<3, 1>(0, 3) = (predicted - touched).rowwise().mean();
  }
  const Eigen::Matrix3d r = fit.block<3, 3>(0, 0);
  const Eigen::Vector3d t = fit.block<3, 1>(0, 3);
  double rss = 0.0, moved = 0.0;
  for (Eigen::Index i = 0; i < touched.cols(); ++i) {
    const Eigen::Vector3d q = r * touched.col(i) + t;
    rss += (q - predicted.col(i)).squaredNorm();
    moved = std::max(moved, (q - touched.col(i)).norm());
  }
  const double rms = std::sqrt(rss / static_cast<double>(touched.cols()));
  if (!(rms <= std::max(3.0 * expected, 0.3)) || !(moved > 10.0 * std::max(expected, 0.03))) return std::nullopt;
  const double turn_deg = Eigen::AngleAxisd(r).angle() * calib::kDegPerRad;
  // A shift of a few mm is a bad touch of the one contact the translation rests on, not a frame:
  // another frame moves the checks off the board (or by exactly a contact's position).
  constexpr double kFarMm = 50.0;
  const std::string agree = fmt::format(" (then within {:.2f} mm RMS of where the calibration puts their markers)", rms);
  if (turn_deg < 0.5) {
    const Eigen::Vector3d d = (predicted - touched).rowwise().mean();
    // Written as offsets from a contact: the shift is that contact's position.
    for (std::size_t k = 0; k < contacts.size(); ++k) {
      if ((d - contacts[k].base_mm).norm() <= std::max(5.0 * expected, 1.0)) {
        return fmt::format(
            "the checks agree with the calibration once {} is added to each{}: they were written as offsets from "
            "{}; write every check as the TCP position the controller showed when touching it",
            naming.ofContact(static_cast<int>(k)), agree, naming.ofContact(static_cast<int>(k)));
      }
    }
    if (!(d.norm() > kFarMm)) return std::nullopt;
    return fmt::format(
        "the checks agree with the calibration once each is moved by [{:.2f}, {:.2f}, {:.2f}] mm{}: they were written "
        "in another frame than the robot positions and contacts (a user or work frame, or relative to a point); write "
        "every check as the TCP position the controller showed, in the frame of the robot positions",
        d.x(), d.y(), d.z(), agree);
  }
  if (!(moved > kFarMm)) return std::nullopt;
  const Eigen::AngleAxisd aa(r);
  return fmt::format(
      "the checks agree with the calibration once turned {:.1f} deg about [{:.2f}, {:.2f}, {:.2f}] and moved by "
      "[{:.1f}, {:.1f}, {:.1f}] mm{}: they were recorded in another frame than the robot positions and contacts (a "
      "user or work frame); record them in the frame of the robot positions",
      turn_deg, aa.axis().x(), aa.axis().y(), aa.axis().z(), t.x(), t.y(), t.z(), agree);
}

std::vector<std::string> diagnoseFixedSensorTouches(const Dataset& dataset, const calib::EyeToHandProblem& problem,
                                                    const calib::EyeToHandResult& result, const calib::Naming& naming) {
  std::vector<std::string> findings;
  // base_T_sensor is set when ok and on checks_disagree (calib/eye_to_hand/eye_to_hand.h); else nothing to test.
  const bool fitted = result.ok() || result.status == calib::Status::checks_disagree;
  if (!fitted || result.markers.empty()) return findings;
  // Where the fit puts every marker the sensor sees, in base: a touch that lies on another
  // marker than it names is that marker's (nearestMarker: within 0.3 pitch, 3x nearer).
  std::map<int, Eigen::Vector3d> base;
  for (const auto& m : result.markers) base[m.marker] = result.rotation * m.sensor_mm + result.translation_mm;
  nameTouchedMarkers(dataset, base, naming,
                     {problem.contacts, problem.checks, result.outlier_contacts, result.checks, result.check_gate},
                     findings);
  return findings;
}

}  // namespace gantrycal::pipeline
