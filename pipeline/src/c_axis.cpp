// A dataset's C axis before the hand-eye solve (c_axis.h; docs/dataset-format.md, "A C axis").
#include <gantrycal/pipeline/c_axis.h>
#include <gantrycal/calib/angles.h>
#include <gantrycal/calib/c_axis/turned_numbering.h>

#include <fmt/format.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <optional>

namespace gantrycal::pipeline {

namespace {

/// Readings closer than this are one angle (calib::ToolAxisOptions::same_angle_deg).
constexpr double kSameAngleDeg = 0.01;

bool atZero(const TouchEntry& t) { return std::abs(t.c_deg.value_or(0.0)) < kSameAngleDeg; }

/// "contacts[2] (marker [0, 8] at C = 90 deg)".
std::string touchAt(const char* list, std::size_t i, const TouchEntry& t) {
  return fmt::format("{}[{}] ({} at C = {:g} deg)", list, i, "marker " + t.marker.toString(), t.c_deg.value_or(0.0));
}

/// The first touch away from C = 0, named with where it is written; empty when every touch is at 0.
std::string firstTurned(const Dataset& ds) {
  for (std::size_t i = 0; i < ds.contacts.size(); ++i) {
    if (!atZero(ds.contacts[i])) {
      return fmt::format("{}:{}: {}", ds.file.string(), ds.contacts[i].line, touchAt("contacts", i, ds.contacts[i]));
    }
  }
  for (std::size_t i = 0; i < ds.checks.size(); ++i) {
    if (!atZero(ds.checks[i])) {
      return fmt::format("{}:{}: {}", ds.file.string(), ds.checks[i].line, touchAt("checks", i, ds.checks[i]));
    }
  }
  return {};
}

/// "contacts[0], [3] and [5] at 3 C angles" (the solver's messages add the marker).
std::string combinedLabel(const std::vector<std::size_t>& entries) {
  std::string list = fmt::format("contacts[{}]", entries.front());
  for (std::size_t j = 1; j < entries.size(); ++j) {
    list += fmt::format("{}[{}]", j + 1 == entries.size() ? " and " : ", ", entries[j]);
  }
  return fmt::format("{} at {} C angles", list, entries.size());
}

/// "checks[2] at C = -150 deg" (the solver's messages add the marker).
std::string labelAt(const char* list, std::size_t i, const TouchEntry& t) {
  return fmt::format("{}[{}] at C = {:g} deg", list, i, t.c_deg.value_or(0.0));
}

/// The solver's touch k is contacts[entry_of[k]].
calib::Naming touchNaming(const Dataset& ds, const std::vector<std::size_t>& entry_of) {
  calib::Naming naming;
  std::vector<std::string> names;  // copies: the functions outlive the call
  // (The solver adds the marker and the angle itself.)
  for (const std::size_t i : entry_of) names.push_back(fmt::format("contacts[{}]", i));
  naming.contact = [names](int k) {
    const auto i = static_cast<std::size_t>(k);
    return i < names.size() ? names[i] : "touch " + std::to_string(k + 1);
  };
  const Board board = ds.board;
  naming.marker = [board](int id) {
    return "marker " + (id >= 0 && id < board.markerCount() ? board.marker(id).toString() : std::to_string(id));
  };
  return naming;
}

/// The C angle from a to b, wrapped into (-180, 180] deg.
double turnDeg(double a, double b) {
  double d = std::remainder(b - a, 360.0);
  if (d <= -180.0) d += 360.0;
  return d;
}

/// What one pair of captures at one robot position shows: before_c (the board in one place),
/// after_c (turned by the C angle between them), or nullopt with `*moved` set (neither).
struct PairView {
  std::optional<CAxisSensor> seen;
  bool moved = false;
  std::string text;
};

/// The RMS distance of the markers two captures share and the angle of the rigid motion (Umeyama
/// 1991) between them, b's ids mapped by `map` (empty: as they are); nullopt below 4 shared.
std::optional<std::pair<double, double>> pairMotion(const SeenMarkers& ma, const SeenMarkers& mb,
                                                    const std::vector<int>& map) {
  std::vector<Eigen::Vector3d> pa, pb;
  for (std::size_t i = 0; i < ma.ids.size(); ++i) {
    for (std::size_t j = 0; j < mb.ids.size(); ++j) {
      const int id = map.empty() || mb.ids[j] < 0 || mb.ids[j] >= static_cast<int>(map.size())
                         ? mb.ids[j]
                         : map[static_cast<std::size_t>(mb.ids[j])];
      if (id != ma.ids[i]) continue;
      pa.push_back(ma.sensor_mm[i]);
      pb.push_back(mb.sensor_mm[j]);
      break;
    }
  }
  if (pa.size() < 4) return std::nullopt;
  Eigen::Matrix3Xd src(3, static_cast<Eigen::Index>(pa.size())), dst(3, static_cast<Eigen::Index>(pa.size()));
  double sq = 0.0;
  for (std::size_t i = 0; i < pa.size(); ++i) {
    src.col(static_cast<Eigen::Index>(i)) = pa[i];
    dst.col(static_cast<Eigen::Index>(i)) = pb[i];
    sq += (pb[i] - pa[i]).squaredNorm();
  }
  const Eigen::Matrix4d t = Eigen::umeyama(src, dst, false);
  return std::make_pair(std::sqrt(sq / static_cast<double>(pa.size())),
                        Eigen::AngleAxisd(Eigen::Matrix3d(t.topLeftCorner<3, 3>())).angle() * calib::kDegPerRad);
}

PairView comparePair(const Board& board, const CaptureSpec& a, const CaptureSpec& b, const SeenMarkers& ma,
                     const SeenMarkers& mb) {
  PairView view;
  const double turn = turnDeg(a.c_deg.value_or(0.0), b.c_deg.value_or(0.0));
  const auto as_seen = pairMotion(ma, mb, {});
  if (!as_seen) return view;
  const double apart_mm = as_seen->first;
  double turned_deg = as_seen->second;
  // A grid numbered as each image shows it: a view turned by C may carry the numbering turned by
  // the board's own symmetry (calib/c_axis/turned_numbering.h), so the turn is looked for with
  // each of them.
  if (apart_mm >= 1.0) {
    for (const int q : calib::boardQuarterTurns(board)) {
      if (q == 0) continue;
      const auto mapped = pairMotion(ma, mb, calib::turnedIds(board, q));
      if (mapped && std::abs(mapped->second - std::abs(turn)) < std::abs(turned_deg - std::abs(turn))) {
        turned_deg = mapped->second;
      }
    }
  }
  const std::string pair = fmt::format("captures '{}' and '{}' (one robot position, C = {:g} and {:g} deg)", a.id, b.id,
                                       a.c_deg.value_or(0.0), b.c_deg.value_or(0.0));
  if (apart_mm < 1.0) {
    view.seen = CAxisSensor::before_c;
    view.text = fmt::format("{} see the board in one place ({:.2f} mm RMS apart): the sensor does not turn with C", pair,
                            apart_mm);
  } else if (std::abs(turned_deg - std::abs(turn)) < 0.25 * std::abs(turn)) {
    view.seen = CAxisSensor::after_c;
    view.text = fmt::format("{} see the board turned by {:.1f} deg: the sensor turns with C", pair, turned_deg);
  } else {
    view.moved = true;
    view.text = fmt::format("{} see the board {:.2f} mm RMS apart and turned by {:.1f} deg, neither in one place (the "
                            "sensor before C) nor turned by the {:.1f} deg C turned (after C)",
                            pair, apart_mm, turned_deg, std::abs(turn));
  }
  return view;
}

/// The dataset the solve takes (into `solved`, a copy of `ds`): one contact per marker, in the
/// order they first appear; a marker touched at several angles at the base position the fit
/// gives it (the touches' mean through the axis; without an axis, `axis` null: the TCP on it, their
/// mean), a marker touched once where the TCP stood, and every check where the TCP stood, with
/// what the axis's error adds to it (tcpOffsetCovariance).
void mergeTouches(const Dataset& ds, const calib::ToolAxisResult* axis, Dataset& solved) {
  solved.contacts.clear();
  std::vector<char> done(ds.contacts.size(), 0);
  auto moved = [&](TouchEntry& e) {
    if (!axis) return;
    const double c = e.c_deg.value_or(0.0);
    e.base_mm += axis->tcpOffsetAt(c);
    e.c_covariance_mm2 = axis->tcpOffsetCovariance(c);
    e.c_corrected = !atZero(e);
  };
  for (std::size_t first = 0; first < ds.contacts.size(); ++first) {
    if (done[first]) continue;
    const int marker = ds.board.index(ds.contacts[first].marker);
    std::vector<std::size_t> entries;
    for (std::size_t i = first; i < ds.contacts.size(); ++i) {
      if (ds.board.index(ds.contacts[i].marker) == marker) {
        entries.push_back(i);
        done[i] = 1;
      }
    }
    TouchEntry e = ds.contacts[first];
    std::optional<Eigen::Vector3d> fitted;
    if (axis) {
      const auto slot = std::find(axis->markers.begin(), axis->markers.end(), marker);
      if (slot != axis->markers.end()) fitted = axis->marker_base_mm[static_cast<std::size_t>(slot - axis->markers.begin())];
    }
    if (entries.size() >= 2) {
      if (fitted && fitted->allFinite()) {
        e.base_mm = *fitted;
      } else {
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (const std::size_t i : entries) mean += ds.contacts[i].base_mm;
        e.base_mm = mean / static_cast<double>(entries.size());
      }
      e.label = combinedLabel(entries);
      e.c_corrected = true;
    } else {
      moved(e);
      e.label = atZero(e) ? fmt::format("contacts[{}]", first) : labelAt("contacts", first, e);
    }
    e.c_deg.reset();
    solved.contacts.push_back(e);
  }
  for (std::size_t i = 0; i < solved.checks.size(); ++i) {
    TouchEntry& e = solved.checks[i];
    if (!atZero(e)) e.label = labelAt("checks", i, e);
    moved(e);
    e.c_deg.reset();
  }
}

}  // namespace

CAxisMountEvidence checkCAxisMounting(const Dataset& ds, const std::vector<SeenMarkers>& captures) {
  CAxisMountEvidence out;
  if (!ds.c_axis) return out;
  if (ds.mounting == Mounting::eye_to_hand) {
    if (ds.c_axis->automatic) out.seen = CAxisSensor::before_c;  // a fixed sensor cannot turn with C
    return out;
  }
  const std::string where = fmt::format("{}:{}: 'c_axis.sensor'", ds.file.string(), ds.c_axis->line);
  const std::vector<std::pair<int, int>> pairs = mountingPairs(ds);
  for (const auto& [ia, ib] : pairs) {
    const auto i = static_cast<std::size_t>(ia), j = static_cast<std::size_t>(ib);
    if (j >= captures.size()) continue;
    const PairView view = comparePair(ds.board, ds.captures[i], ds.captures[j], captures[i], captures[j]);
    if (view.moved) {
      out.refusal = "c_axis_mounting";
      out.error = view.text + ": the board (or the sensor on its mount) moved between them; fix it and capture "
                              "again, or remove one of them";
      return out;
    }
    if (!view.seen) continue;
    if (out.seen && *out.seen != *view.seen) {
      out.refusal = "c_axis_mounting";
      out.error = out.evidence + ", but " + view.text + ": the board (or the sensor) moved between some of them; "
                                                        "fix it and capture again";
      return out;
    }
    if (!out.seen) {
      out.seen = view.seen;
      out.evidence = view.text;
    }
  }
  if (ds.c_axis->automatic && !out.seen) {
    out.refusal = "c_axis_mounting";
    const std::string how =
        std::string("capture the board twice at one stop, at C = 0 and at an angle 5 deg or more away that keeps it "
                    "in view (a sensor turning with C swings about the axis: 20 deg is often enough") +
        (ds.board.pattern == Pattern::chessboard || ds.board.pattern == Pattern::circles
             ? "; with a grid board and a sensor turning with C, also a second robot position moved in X or Y "
               "at that angle"
             : "") +
        "), or say sensor: before_c (on the Z carriage) or after_c (turning with the tool)";
    if (pairs.empty()) {
      out.error = where + ": auto tells where the sensor sits from two captures at one robot position at C angles 5 "
                          "deg or more apart, and no two captures are: " + how;
    } else {
      const CaptureSpec& a = ds.captures[static_cast<std::size_t>(pairs.front().first)];
      const CaptureSpec& b = ds.captures[static_cast<std::size_t>(pairs.front().second)];
      out.error = fmt::format("{}: auto tells where the sensor sits from two captures at one robot position at C "
                              "angles 5 deg or more apart, and no such pair shares 4 markers with depth (captures "
                              "'{}' and '{}', C = {:g} and {:g} deg): {}",
                              where, a.id, b.id, a.c_deg.value_or(0.0), b.c_deg.value_or(0.0), how);
    }
    return out;
  }
  if (!ds.c_axis->automatic && out.seen && *out.seen != ds.c_axis->sensor) {
    out.refusal = "c_axis_mounting";
    out.error = fmt::format("{}: says {}, but {}; set sensor: {} (or auto)", where, toString(ds.c_axis->sensor),
                            out.evidence, toString(*out.seen));
  }
  return out;
}

std::vector<std::pair<int, int>> mountingPairs(const Dataset& ds) {
  std::vector<std::pair<int, int>> pairs;
  for (std::size_t i = 0; i < ds.captures.size(); ++i) {
    for (std::size_t j = i + 1; j < ds.captures.size(); ++j) {
      const CaptureSpec& a = ds.captures[i];
      const CaptureSpec& b = ds.captures[j];
      if ((a.robot_mm - b.robot_mm).norm() > 0.05) continue;
      if (std::abs(turnDeg(a.c_deg.value_or(0.0), b.c_deg.value_or(0.0))) < 5.0) continue;
      pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
    }
  }
  return pairs;
}

CAxisPreparation prepareCAxis(const Dataset& ds, const calib::NoiseModel& noise) {
  CAxisPreparation out;
  out.dataset = ds;
  if (!ds.c_axis) return out;
  const std::string where = fmt::format("{}:{}: 'c_axis'", ds.file.string(), ds.c_axis->line);
  if (ds.c_axis->sensor == CAxisSensor::after_c) {
    // The touches stay as touched: the sensor-after-C solve applies the axis itself
    // (calib/c_axis/sensor_after_c.h (2)). Its captures see the board turned by C: a ChArUco
    // board's corners keep their ids, a chessboard or symmetric circle grid is renumbered from the
    // moves at each angle (calib/c_axis/turned_numbering.h); an asymmetric grid is not.
    if (ds.board.pattern == Pattern::asymmetric_circles) {
      out.refusal = "c_axis_after_c";
      out.error = fmt::format(
          "{}: a sensor that turns with the C axis sees the board turned by C, and an asymmetric circle grid ({}) is not numbered "
          "the same way in every view (its staggered rows read as columns a quarter turn on). Use a ChArUco board "
          "(board: pattern: charuco; its corners keep their ids at any turn), a chessboard or a symmetric circle "
          "grid (with a robot move across Z at every C angle); or capture and touch at one C angle only and leave "
          "c_axis out (the calibration then holds at that angle); if the sensor sits on the Z carriage and only the "
          "tool turns, declare sensor: before_c",
          where, ds.board.describe());
    }
    return out;
  }
  const std::string turned = firstTurned(ds);
  if (turned.empty()) {
    out.warnings.push_back(
        "c_axis: every touch is at C = 0 deg, so the C axis is not measured: tool_T_sensor holds at any C, but where "
        "the TCP goes when C turns is unknown. To measure it, touch one marker at 4 or more C angles over 180 deg or "
        "more (contacts with c_deg; docs/dataset-format.md, \"A C axis\")");
    return out;
  }

  // The axis from the markers touched at several angles (a marker touched once is an ordinary
  // contact: it says nothing about the axis).
  std::vector<calib::CAxisTouch> touches;
  std::vector<std::size_t> entry_of;  // per touch: its index in contacts
  for (std::size_t i = 0; i < ds.contacts.size(); ++i) {
    const TouchEntry& t = ds.contacts[i];
    const auto same = std::count_if(ds.contacts.begin(), ds.contacts.end(), [&](const TouchEntry& o) {
      return ds.board.index(o.marker) == ds.board.index(t.marker);
    });
    if (same < 2) continue;
    touches.push_back({ds.board.index(t.marker), t.base_mm, t.c_deg.value_or(0.0)});
    entry_of.push_back(i);
  }
  calib::ToolAxisOptions options;
  options.touch_sigma_mm = noise.contact_sigma_mm;
  options.robot_sigma_mm = noise.robot_sigma_mm;
  options.naming = touchNaming(ds, entry_of);
  out.axis = calib::solveToolAxis(touches, options);
  for (const std::size_t i : entry_of) out.axis_contacts.push_back(static_cast<int>(i));
  const calib::ToolAxisResult& axis = *out.axis;
  for (const std::string& w : axis.warnings) out.warnings.push_back("C axis: " + w);
  // A refusal naming a touch says where it is written.
  const std::string named =
      axis.touch_stands_out && axis.worst_touch >= 0 && static_cast<std::size_t>(axis.worst_touch) < entry_of.size()
          ? fmt::format("{}:{}: ", ds.file.string(), ds.contacts[entry_of[static_cast<std::size_t>(axis.worst_touch)]].line)
          : where + ": ";
  switch (axis.status) {
    case calib::ToolAxisStatus::ok: break;
    case calib::ToolAxisStatus::tool_on_axis:
      out.warnings.push_back("C axis: " + axis.message + "; the touches are used as they are");
      mergeTouches(ds, nullptr, out.dataset);
      return out;
    case calib::ToolAxisStatus::touches_disagree:
      out.refusal = "c_axis_touches_disagree";
      out.error = named + "the C axis: " + axis.message;
      return out;
    case calib::ToolAxisStatus::invalid_input:
      if (touches.empty()) {
        out.refusal = "c_axis_not_measured";
        out.error = turned +
                    " is a touch away from C = 0: the TCP then stands off where the robot's position puts it by the C "
                    "axis's offset, and no marker among the contacts is touched at several C angles to measure it: "
                    "touch one marker with the TCP at C = 0, 90, 180 and 270 deg (or more angles over 180 deg or "
                    "more), each a contact with its c_deg";
        return out;
      }
      out.refusal = "invalid_input";
      out.error = where + ": the C axis: " + axis.message;
      return out;
    case calib::ToolAxisStatus::too_few_angles:
    case calib::ToolAxisStatus::span_too_small:
    case calib::ToolAxisStatus::no_solution:
      out.refusal = "c_axis_not_measured";
      out.error = fmt::format(
          "{} is a touch away from C = 0: the TCP then stands off where the robot's position puts it by the C axis's "
          "offset, and the contacts do not measure the axis: {}",
          turned, axis.message);
      return out;
  }
  mergeTouches(ds, &axis, out.dataset);
  return out;
}

}  // namespace gantrycal::pipeline
