// The capture assistant: pipeline/include/gantrycal/pipeline/assist.h, docs/assist.md.
#include <gantrycal/pipeline/assist.h>

#include <gantrycal/calib/angles.h>
#include <gantrycal/calib/common/geometry.h>
#include <gantrycal/calib/eye_in_hand/displacement_noise.h>
#include <gantrycal/calib/eye_in_hand/move_consistency.h>
#include <gantrycal/calib/eye_in_hand/next_move.h>
#include <gantrycal/calib/eye_in_hand/observation_index.h>
#include <gantrycal/calib/eye_in_hand/rotation.h>
#include <gantrycal/filters/image_io.h>

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <set>
#include <sstream>

namespace gantrycal::pipeline {
namespace fs = std::filesystem;

namespace {

/// A whole token as a finite number.
std::optional<double> number(const std::string& token) {
  if (token.empty()) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(token.c_str(), &end);
  if (end != token.c_str() + token.size() || errno == ERANGE || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<int> integer(const std::string& token) {
  const auto v = number(token);
  if (!v || *v != std::floor(*v) || std::abs(*v) > 1e6) return std::nullopt;
  return static_cast<int>(*v);
}

std::string vec(const Eigen::Vector3d& v) { return fmt::format("[{:.1f}, {:.1f}, {:.1f}]", v.x(), v.y(), v.z()); }
/// As typed: every digit kept (a position in metres must not print as [0.4, 0.4, 0.0]).
std::string typed(const Eigen::Vector3d& v) { return fmt::format("[{:g}, {:g}, {:g}]", v.x(), v.y(), v.z()); }

std::string sigmaText(double v, const char* format) {
  return std::isfinite(v) ? fmt::format(fmt::runtime(format), v) : std::string("undetermined");
}

/// Multiples of 5 mm, at least 10.
double roundLength(double mm) { return std::max(10.0, 5.0 * std::floor(mm / 5.0)); }

std::string inputForms(const Board& board) {
  const std::string m = board.pattern == Pattern::charuco ? "ID" : "ROW COL";
  return "a robot position 'X Y Z' (mm, as the controller shows it), 'robot ID X Y Z', 'skip', 'drop ID', "
         "'touches', 'contact " + m + " X Y Z', 'check " + m + " X Y Z', 'untouch " + m + "', 'done' or 'quit'";
}

/// Where the first capture's pinhole puts a point: u = fx x / z + cx (and v), fitted to its markers
/// (fitMarkerPinhole, as maxMoveInView uses it); the board in view is every marker inside the image less a border of an
/// eighth of the markers' extent (the board's margin).
struct View {
  double fx = 0, cx = 0, fy = 0, cy = 0, border_u = 0, border_v = 0;
  int width = 0, height = 0;
  bool ok = false;
};

View viewOf(const CaptureResult& c) {
  View view;
  const std::optional<MarkerPinhole> pin = fitMarkerPinhole(c);
  if (!pin) return view;
  view = {pin->fx, pin->cx, pin->fy, pin->cy, (pin->u_max - pin->u_min) / 8.0, (pin->v_max - pin->v_min) / 8.0,
          c.width, c.height, true};
  return view;
}

/// Whether every marker of `c`, moved as the sensor sees a head move `move_mm` (base frame) with
/// the rotation `sensor_R_base`, stays in view.
bool staysInView(const CaptureResult& c, const View& view, const Eigen::Matrix3d& sensor_R_base,
                 const Eigen::Vector3d& move_mm) {
  if (!view.ok) return true;  // nothing to judge by
  const Eigen::Vector3d shift = sensor_R_base * move_mm;
  for (const auto& m : c.markers) {
    if (!m.valid()) continue;
    const Eigen::Vector3d p = Eigen::Vector3d(m.x, m.y, m.z) - shift;
    if (!(p.z() > 0.0)) return false;
    const double u = view.fx * p.x() / p.z() + view.cx, v = view.fy * p.y() / p.z() + view.cy;
    if (u < view.border_u || u > view.width - 1.0 - view.border_u || v < view.border_v ||
        v > view.height - 1.0 - view.border_v) {
      return false;
    }
  }
  return true;
}

/// The mean displacement of the markers captures `a` and `b` both saw, b's position less a's
/// (sensor frame, mm); `shared` receives how many (0: none, and the mean is zero).
Eigen::Vector3d meanSharedShift(const CaptureResult& a, const CaptureResult& b, int* shared) {
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& mb : b.markers) {
    if (!mb.valid()) continue;
    for (const auto& ma : a.markers) {
      if (ma.valid() && ma.id == mb.id) {
        d += Eigen::Vector3d(mb.x - ma.x, mb.y - ma.y, mb.z - ma.z);
        ++n;
      }
    }
  }
  if (shared) *shared = n;
  return n > 0 ? Eigen::Vector3d(d / n) : d;
}

}  // namespace

std::optional<TravelLimits> parseTravel(const std::string& text, std::string* error) {
  const auto fail = [&](const std::string& why) -> std::optional<TravelLimits> {
    if (error) *error = "'" + text + "': " + why + "; give XMIN:XMAX,YMIN:YMAX,ZMIN:ZMAX in mm as the controller shows "
                        "them, e.g. 0:1200,0:800,-300:0";
    return std::nullopt;
  };
  TravelLimits travel;
  std::size_t at = 0;
  for (int axis = 0; axis < 3; ++axis) {
    std::size_t comma = text.find(',', at);
    if (axis < 2 && comma == std::string::npos) return fail("three ranges are needed, one per axis");
    if (axis == 2) {
      if (comma != std::string::npos) return fail("more than three ranges");
      comma = text.size();
    }
    const std::string range = text.substr(at, comma - at);
    const std::size_t colon = range.find(':');
    const char name = static_cast<char>('X' + axis);
    if (colon == std::string::npos) return fail(std::string(1, name) + "'s range '" + range + "' has no ':'");
    double v[2];
    const std::string parts[2] = {range.substr(0, colon), range.substr(colon + 1)};
    for (int k = 0; k < 2; ++k) {
      char* end = nullptr;
      v[k] = std::strtod(parts[k].c_str(), &end);
      if (parts[k].empty() || end != parts[k].c_str() + parts[k].size() || !std::isfinite(v[k])) {
        return fail(std::string(1, name) + "'s " + (k == 0 ? "minimum" : "maximum") + " '" + parts[k] +
                    "' is not a number");
      }
    }
    if (!(v[0] < v[1])) return fail(std::string(1, name) + "'s minimum is not below its maximum");
    travel.min_mm(axis) = v[0];
    travel.max_mm(axis) = v[1];
    at = comma + 1;
  }
  return travel;
}

std::string toString(const TravelLimits& travel) {
  return fmt::format("{}:{},{}:{},{}:{}", travel.min_mm.x(), travel.max_mm.x(), travel.min_mm.y(), travel.max_mm.y(),
                     travel.min_mm.z(), travel.max_mm.z());
}

AssistInput parseAssistInput(const std::string& line, const Board& board) {
  AssistInput in;
  std::string text = line.substr(0, line.find('#'));
  for (char& c : text) {
    if (c == ',' || c == '[' || c == ']' || c == '\t' || c == '\r') c = ' ';
  }
  std::istringstream words(text);
  std::vector<std::string> t;
  for (std::string w; words >> w;) t.push_back(w);
  if (t.empty()) return in;
  auto invalid = [&](const std::string& why) {
    in.kind = AssistInput::Kind::invalid;
    in.error = "'" + line + "': " + why;
    return in;
  };
  auto position = [&](std::size_t from) -> bool {
    if (t.size() != from + 3) return false;
    for (int i = 0; i < 3; ++i) {
      const auto v = number(t[from + static_cast<std::size_t>(i)]);
      if (!v) return false;
      in.mm(i) = *v;
    }
    return true;
  };
  // The marker at t[1] (ChArUco: its id) or t[1], t[2] (row, col); the error when they are not whole numbers.
  auto marker = [&](bool charuco) -> std::string {
    if (charuco) {
      const auto id = integer(t[1]);
      if (!id) return "the marker is the ChArUco corner's id, a whole number";
      in.marker.id = *id;
    } else {
      const auto row = integer(t[1]), col = integer(t[2]);
      if (!row || !col) return "the marker's row and column are whole numbers";
      in.marker.row = *row;
      in.marker.col = *col;
    }
    return "";
  };
  const std::string& head = t[0];
  if (number(head)) {
    if (!position(0)) return invalid("a robot position is three numbers, X Y Z in mm");
    in.kind = AssistInput::Kind::robot;
    return in;
  }
  if (head == "robot") {
    if (position(1)) {
      in.kind = AssistInput::Kind::robot;
    } else if (t.size() == 5 && position(2)) {
      in.kind = AssistInput::Kind::robot_for;
      in.capture = t[1];
    } else {
      return invalid("use 'robot X Y Z' (the next capture's position) or 'robot ID X Y Z' (capture ID's)");
    }
    return in;
  }
  if (head == "contact" || head == "check") {
    in.kind = head == "contact" ? AssistInput::Kind::contact : AssistInput::Kind::check;
    const bool charuco = board.pattern == Pattern::charuco;
    const std::size_t first = charuco ? 2 : 3;
    if (t.size() != first + 3 || !position(first)) {
      return invalid(charuco ? "use '" + head + " ID X Y Z': the ChArUco corner's id, then the TCP's position in mm"
                             : "use '" + head + " ROW COL X Y Z': the marker's row and column, then the TCP's position in mm");
    }
    if (const std::string why = marker(charuco); !why.empty()) return invalid(why);
    if (!board.contains(in.marker)) {
      return invalid("marker " + in.marker.toString() + " is not on the board (" + board.describe() + ")");
    }
    return in;
  }
  if (head == "untouch") {
    in.kind = AssistInput::Kind::untouch;
    const bool charuco = board.pattern == Pattern::charuco;
    if (t.size() != (charuco ? 2u : 3u)) return invalid(charuco ? "use 'untouch ID'" : "use 'untouch ROW COL'");
    if (const std::string why = marker(charuco); !why.empty()) return invalid(why);
    return in;
  }
  const bool one = t.size() == 1;
  if (one && head == "skip") in.kind = AssistInput::Kind::skip;
  else if (one && head == "touches") in.kind = AssistInput::Kind::touches;
  else if (one && head == "done") in.kind = AssistInput::Kind::done;
  else if (one && head == "quit") in.kind = AssistInput::Kind::quit;
  else if (head == "drop" && t.size() == 2) {
    in.kind = AssistInput::Kind::drop;
    in.capture = t[1];
  } else {
    return invalid("expected " + inputForms(board));
  }
  return in;
}

AssistSession::AssistSession(Dataset setup, PipelineConfig config, AssistOptions options, Say say)
    : setup_(std::move(setup)), config_(std::move(config)), options_(std::move(options)), say_(std::move(say)) {
  setup_.captures.clear();
  setup_.contacts.clear();
  setup_.checks.clear();
}

bool AssistSession::addCapture(const CaptureSpec& spec, std::string* error) {
  Dataset one = setup_;
  one.captures = {spec};
  RunOptions run;
  run.threads = 1;
  run.thumbnails = false;
  run.annotate = !options_.picture_dir.empty();
  std::vector<CaptureResult> results = runCaptureStages(one, config_, run);
  CaptureResult& r = results.front();
  // Unreadable while loading: a file not complete yet (any later stage's failure is the capture's).
  const bool loading = r.stages.empty() || r.stages.back().stage == "load";
  if (!r.ok && r.refusal == "capture_unreadable" && loading) {
    if (error) *error = r.error;
    return false;
  }
  if (phase_ != Phase::captures) {
    say_("capture '" + spec.id + "' came after the touches began: not used");
    return true;
  }
  for (const auto& s : stops_) {
    if (s.spec.id == spec.id) {
      say_("capture '" + spec.id + "' again: a capture of that name was read already; this one is not used "
           "(let the sensor's software write each capture under a new name)");
      return true;
    }
  }
  Stop stop;
  stop.spec = spec;
  stop.result = std::move(r);
  stop.positioned = setup_.mounting == Mounting::eye_to_hand;
  // Only the first capture with the board can be the reference whose picture the touches use
  // (a later one only when that is dropped, and then without a picture): the others' full-size
  // annotated images are not kept.
  const bool first_ok = std::none_of(stops_.begin(), stops_.end(), [](const Stop& st) { return st.result.ok; });
  if (!first_ok) stop.result.annotated.release();
  stops_.push_back(std::move(stop));
  results_.push_back(stops_.back().result);
  results_.back().annotated.release();
  if (stops_.back().positioned) {
    sayCapture(stops_.size() - 1);
    checkStops();
  }
  return true;
}

std::optional<std::string> AssistSession::waitingFor() const {
  for (const auto& s : stops_) {
    if (!s.positioned) return s.spec.id;
  }
  return std::nullopt;
}

std::string AssistSession::waitsFor(const AssistInput& in) const {
  using K = AssistInput::Kind;
  if (phase_ == Phase::finished || phase_ == Phase::quit) return "the session has ended";
  const bool fixed = setup_.mounting == Mounting::eye_to_hand;
  const auto waiting = waitingFor();
  switch (in.kind) {
    case K::robot:
    case K::skip:
      return waiting || fixed || phase_ != Phase::captures ? "" : "the next capture";
    case K::touches:
    case K::done:
    case K::contact:
    case K::check: {
      if (waiting) return "the robot position of capture '" + *waiting + "'";
      std::string why;
      if (phase_ == Phase::captures && !touchesCanStart(&why)) return why;
      return "";
    }
    default:
      return "";
  }
}

bool AssistSession::ready(const AssistInput& in) const { return waitsFor(in).empty(); }

bool AssistSession::touchesCanStart(std::string* why) const {
  const std::vector<std::size_t> kept = keptStops();
  const bool fixed = setup_.mounting == Mounting::eye_to_hand;
  const std::size_t need = fixed ? 1 : 3;
  if (kept.size() < need) {
    if (why) {
      *why = fmt::format("{} usable capture{} {}", need, need == 1 ? "" : "s",
                         fixed ? "of the board" : "with their robot positions (a reference and moves in two directions)");
    }
    return false;
  }
  if (!fixed && !rotationSoFar()) {
    if (why) *why = "a capture moved in a second direction (the moves so far lie on one line)";
    return false;
  }
  return true;
}

std::vector<std::size_t> AssistSession::keptStops() const {
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < stops_.size(); ++i) {
    const Stop& st = stops_[i];
    if (st.result.ok && st.positioned && !st.skipped && !st.dropped) kept.push_back(i);
  }
  return kept;
}

Dataset AssistSession::datasetOf(const std::vector<std::size_t>& stops) const {
  Dataset ds = setup_;
  for (const std::size_t i : stops) ds.captures.push_back(stops_[i].spec);
  for (const auto& t : touches_) (t.contact ? ds.contacts : ds.checks).push_back(t.entry);
  return ds;
}

Dataset AssistSession::dataset() const { return datasetOf(keptStops()); }

void AssistSession::apply(const AssistInput& in) {
  using K = AssistInput::Kind;
  const bool fixed = setup_.mounting == Mounting::eye_to_hand;
  switch (in.kind) {
    case K::empty:
      return;
    case K::invalid:
      say_("input " + in.error);
      return;
    case K::quit:
      phase_ = Phase::quit;
      say_("quit: nothing written");
      return;
    case K::robot:
    case K::skip: {
      if (fixed) {
        say_("input: mounting eye_to_hand has no robot positions (the sensor is fixed): the line is not used");
        return;
      }
      if (phase_ != Phase::captures) {
        say_("input: a robot position after the touches began: not used (touch markers with 'contact' or 'check')");
        return;
      }
      for (std::size_t i = 0; i < stops_.size(); ++i) {
        Stop& s = stops_[i];
        if (s.positioned) continue;
        s.positioned = true;
        if (in.kind == K::skip) {
          s.skipped = true;
          say_("capture '" + s.spec.id + "': skipped, left out (`robot " + s.spec.id + " X Y Z` takes it back)");
          return;
        }
        s.spec.robot_mm = setup_.robot_axes.toBase(in.mm);
        sayCapture(i);
        checkStops();
        return;
      }
      return;
    }
    case K::robot_for:
    case K::drop: {
      if (fixed && in.kind == K::robot_for) {
        say_("input: mounting eye_to_hand has no robot positions: the line is not used");
        return;
      }
      for (std::size_t i = 0; i < stops_.size(); ++i) {
        Stop& s = stops_[i];
        if (s.spec.id != in.capture) continue;
        if (phase_ != Phase::captures) {
          say_("input: the touches have begun; the captures are as they were (" +
               std::string(in.kind == K::drop ? "drop" : "robot ID") + " is not used)");
          return;
        }
        if (in.kind == K::drop) {
          s.dropped = true;
          s.positioned = true;  // no position is waited for
          say_("capture '" + s.spec.id + "': dropped, left out");
          checkStops();
          return;
        }
        const bool first = !s.positioned || s.skipped;
        s.spec.robot_mm = setup_.robot_axes.toBase(in.mm);
        s.positioned = true;
        s.skipped = false;
        if (first) {
          sayCapture(i);
        } else {
          say_("capture '" + s.spec.id + "': robot position now " + typed(in.mm));
        }
        checkStops();
        return;
      }
      say_("input: no capture '" + in.capture + "' in this session");
      return;
    }
    case K::touches:
      if (phase_ == Phase::captures) startTouches();
      return;
    case K::done:
      if (phase_ == Phase::captures) {
        startTouches();
      } else if (phase_ == Phase::touches) {
        finish();
      }
      return;
    case K::contact:
    case K::check:
      if (phase_ == Phase::captures) startTouches();
      if (phase_ == Phase::touches) checkTouch(in.kind == K::contact, in.marker, in.mm);
      return;
    case K::untouch: {
      for (auto it = touches_.begin(); it != touches_.end(); ++it) {
        if (it->entry.marker == in.marker) {
          say_(std::string(it->contact ? "contact " : "check ") + in.marker.toString() + ": taken back");
          touches_.erase(it);
          return;
        }
      }
      say_("input: marker " + in.marker.toString() + " has no touch to take back");
      return;
    }
  }
}

void AssistSession::sayCapture(std::size_t i) {
  const Stop& s = stops_[i];
  const CaptureResult& r = s.result;
  const bool fixed = setup_.mounting == Mounting::eye_to_hand;
  const std::string robot = fixed ? "" : "; robot " + typed(setup_.robot_axes.toController(s.spec.robot_mm));
  if (!r.ok) {
    const std::string prefix = "capture '" + s.spec.id + "': ";
    const std::string why = r.error.rfind(prefix, 0) == 0 ? r.error.substr(prefix.size()) : r.error;
    say_("capture '" + s.spec.id + "' left out" + robot + ": " + why);
    return;
  }
  double z = 0.0;
  int n = 0;
  for (const auto& m : r.markers) {
    if (m.valid()) {
      z += m.z;
      ++n;
    }
  }
  const double share =
      r.board_area_polygon.size() >= 3 && r.width > 0 && r.height > 0
          ? std::abs(cv::contourArea(r.board_area_polygon)) / (static_cast<double>(r.width) * r.height)
          : 0.0;
  const double tilt = std::acos(std::min(1.0, std::abs(r.plane.normal.z()))) * calib::kDegPerRad;
  std::string line = fmt::format("capture '{}': board found, {}/{} markers ({} usable), {:.0f} % of the view, "
                                 "holes {:.1f} % of the board, {:.0f} mm away, tilted {:.1f} deg{}",
                                 s.spec.id, r.markers_found, r.markers_expected, r.markers_valid, 100.0 * share,
                                 100.0 * r.board_area_no_depth_share, n > 0 ? z / n : 0.0, tilt, robot);
  say_(line);
  // At the image's edge the board is cut off, whatever the detector could still find.
  bool edge = false;
  for (const auto& p : r.board_area_polygon) {
    edge = edge || p.x < 1.0f || p.y < 1.0f || p.x > r.width - 2.0f || p.y > r.height - 2.0f;
  }
  if (r.markers_found < r.markers_expected || edge) {
    say_(fmt::format("  problem: the board is cut off in capture '{}' ({} of {} markers found{}): {} so that the "
                     "whole board is in view, capture again, and `drop {}`",
                     s.spec.id, r.markers_found, r.markers_expected, edge ? ", the board at the image's edge" : "",
                     fixed ? "place the board (or the sensor)" : "move the head", s.spec.id));
  }
  if (r.board_area_no_depth_share > 0.2) {
    say_(fmt::format("  problem: {:.0f} % of the board has no depth in capture '{}': light, exposure or the "
                     "board's angle; markers there cannot be used",
                     100.0 * r.board_area_no_depth_share, s.spec.id));
  }
  for (const auto& w : r.warnings) say_("  note: " + w);
}

void AssistSession::checkStops() {
  const std::vector<std::size_t> kept = keptStops();
  if (kept.size() < 2) {
    if (setup_.mounting == Mounting::eye_in_hand) {
      adviseNextMove();
    } else if (!kept.empty()) {
      say_("next: capture again (views average the noise), or type `touches` to go on to the touches");
    }
    return;
  }
  const Dataset ds = datasetOf(kept);
  std::vector<CaptureResult> rs;
  for (std::size_t k = 0; k < kept.size(); ++k) {
    rs.push_back(stops_[kept[k]].result);
    rs.back().index = static_cast<int>(k);
    rs.back().annotated.release();
  }
  const std::string last = ds.captures.back().id;
  bool problem = false;
  if (auto turned = checkBoardOrientation(ds, rs)) {
    say_("  problem: " + *turned);
    problem = true;
  }
  const calib::NoiseModel noise = makeSolveOptions(config_).noise;
  if (setup_.mounting == Mounting::eye_to_hand) {
    // The board is static and the sensor fixed: every capture sees the markers where the first did.
    int n = 0;
    const Eigen::Vector3d d = meanSharedShift(rs.front(), rs.back(), &n);
    if (n > 0 && d.norm() > std::max(0.5, 10.0 * noise.sensor_sigma_mm)) {
      say_(fmt::format("  problem: in capture '{}' the board sits {:.2f} mm from where capture '{}' saw it: with "
                       "mounting eye_to_hand neither may move; fix the board and the sensor, then capture again and "
                       "`drop` the captures of the other position",
                       last, d.norm(), ds.captures.front().id));
    } else {
      say_("next: capture again (views average the noise), or type `touches` to go on to the touches");
    }
    return;
  }
  if (kept.size() == 2) {
    // One move: its length is all that can be compared yet (the rotation needs a second).
    int n = 0;
    const Eigen::Vector3d d = meanSharedShift(rs[0], rs[1], &n);
    if (n > 0) {
      const double sensor = d.norm();
      const double robot = (ds.captures[1].robot_mm - ds.captures[0].robot_mm).norm();
      const calib::MoveConsistencyOptions limits;
      const double limit = limits.floor_mm + limits.floor_relative * robot +
                           limits.significance_sigma *
                               std::sqrt(2.0 * noise.robot_sigma_mm * noise.robot_sigma_mm +
                                         2.0 * noise.sensor_sigma_mm * noise.sensor_sigma_mm / n);
      if (std::abs(sensor - robot) > limit) {
        problem = true;
        const std::string a_id = ds.captures[0].id;
        std::string why;
        if (std::abs(robot * 1000.0 - sensor) <= std::max(limit, 0.03 * sensor)) {
          why = fmt::format("the robot's move reads {:.4f} mm where the sensor saw {:.1f} mm: the positions are in "
                            "metres; give them in mm (`robot ID X Y Z` corrects one)",
                            robot, sensor);
        } else if (std::abs(robot * 25.4 - sensor) <= std::max(limit, 0.03 * sensor)) {
          why = fmt::format("the robot's move reads {:.3f} where the sensor saw {:.1f} mm: the positions are in "
                            "inches; give them in mm",
                            robot, sensor);
        } else if (robot < 1.0 && sensor > 5.0) {
          why = fmt::format("its robot position is the one of capture '{}', yet the board moved {:.1f} mm in the sensor's view: "
                            "type the position it really had (`robot {} X Y Z`), or the board moved: fix it and "
                            "capture both again",
                            a_id, sensor, last);
        } else if (sensor < 1.0 && robot > 5.0) {
          why = fmt::format("the robot moved {:.1f} mm from capture '{}' but the board did not move in the sensor's "
                            "view: the same picture twice, or a position mistyped (`robot {} X Y Z` corrects it)",
                            robot, a_id, last);
        } else {
          why = fmt::format("the robot moved {:.2f} mm from capture '{}' but the sensor saw the board move {:.2f} mm: "
                            "a position mistyped (`robot {} X Y Z` corrects it), or the board moved",
                            robot, a_id, sensor, last);
        }
        say_("  problem: capture '" + last + "': " + why);
      }
    }
  } else {
    const calib::HandEyeProblem p = makeProblem(ds, rs);
    const calib::ObservationIndex index = calib::indexObservations(p);
    const calib::MoveConsistency moves = calib::checkMoveConsistency(
        p, index, std::vector<char>(p.observations.size(), 1), noise, {}, datasetNaming(ds));
    if (!moves.ok) {
      problem = true;
      say_("  problem: " + moves.message + " (here `robot ID X Y Z` corrects a position, `drop ID` leaves a capture out)");
    }
  }
  if (!problem) adviseNextMove();
}

std::optional<Eigen::Matrix3d> AssistSession::rotationSoFar() const {
  const std::vector<std::size_t> kept = keptStops();
  if (kept.size() < 3) return std::nullopt;
  const Dataset ds = datasetOf(kept);
  std::vector<CaptureResult> rs;
  for (std::size_t k = 0; k < kept.size(); ++k) {
    rs.push_back(stops_[kept[k]].result);
    rs.back().index = static_cast<int>(k);
  }
  const calib::HandEyeProblem p = makeProblem(ds, rs);
  const auto fit = calib::fitRotation(p, calib::indexObservations(p));
  if (!fit) return std::nullopt;
  return fit->tool_R_sensor;
}

std::optional<Eigen::Matrix3d> AssistSession::oneMoveRotationGuess(const Dataset& ds,
                                                                   const std::vector<CaptureResult>& rs) const {
  // One direction of moves: the rotation about it is open. What the plan needs of it is where the
  // sensor sees the board: the move seen (R maps the board's shift -s onto the move) and the
  // board's normal towards the sensor as base +Z (a board lying on the table) fix it well enough.
  if (rs.size() < 2 || ds.captures.size() < 2) return std::nullopt;
  const Eigen::Vector3d move = ds.captures[1].robot_mm - ds.captures[0].robot_mm;
  int shared = 0;
  const Eigen::Vector3d shift = meanSharedShift(rs[0], rs[1], &shared);
  if (shared == 0 || move.norm() < 1.0 || shift.norm() < 1e-9) return std::nullopt;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& m : rs[0].markers) {
    if (m.valid()) {
      centre += Eigen::Vector3d(m.x, m.y, m.z);
      ++n;
    }
  }
  Eigen::Vector3d normal_s = rs[0].plane.normal;
  if (normal_s.dot(centre) > 0.0) normal_s = -normal_s;
  const Eigen::Matrix3d tool_R_base = ds.base_R_tool.transpose();
  const Eigen::Matrix3d h = (tool_R_base * move.normalized()) * (-shift).normalized().transpose() +
                            (tool_R_base * Eigen::Vector3d::UnitZ()) * normal_s.normalized().transpose();
  return calib::procrustesRotation(h);
}

std::vector<int> AssistSession::touchOrder() const {
  const std::vector<std::size_t> kept = keptStops();
  std::vector<int> order;
  if (kept.empty()) return order;
  std::vector<int> ids;
  std::vector<Eigen::Vector3d> pos;
  for (const auto& m : stops_[kept.front()].result.markers) {
    if (m.valid()) {
      ids.push_back(m.id);
      pos.emplace_back(m.x, m.y, m.z);
    }
  }
  const std::size_t want = static_cast<std::size_t>(contactsAdvised() + std::max(0, options_.checks_wanted));
  for (const std::size_t i : calib::farthestPointOrder(pos, want)) order.push_back(ids[i]);
  return order;
}

int AssistSession::contactsAdvised() const {
  return std::max(options_.contacts_wanted, setup_.mounting == Mounting::eye_to_hand ? 3 : 1);
}

void AssistSession::adviseNextMove() {
  const std::vector<std::size_t> kept = keptStops();
  if (kept.empty()) return;
  const CaptureResult& first = stops_[kept.front()].result;
  const double view = maxMoveInView(first);
  double z_sum = 0.0;
  int n = 0;
  for (const auto& m : first.markers) {
    if (m.valid()) {
      z_sum += m.z;
      ++n;
    }
  }
  if (n == 0) return;
  if (kept.size() == 1) {
    say_(view >= 10.0
             ? fmt::format("next: jog along X or Y by up to {:.0f} mm (the board stays in view), then capture",
                           roundLength(view))
             : std::string("next: the board fills the view, leaving no room to move it across: move the sensor "
                           "farther from the board (or use a smaller board), then capture again"));
    return;
  }
  const Dataset ds = datasetOf(kept);
  std::vector<CaptureResult> rs;
  for (std::size_t k = 0; k < kept.size(); ++k) {
    rs.push_back(stops_[kept[k]].result);
    rs.back().index = static_cast<int>(k);
  }
  const calib::HandEyeProblem p = makeProblem(ds, rs);
  std::optional<Eigen::Matrix3d> rotation = rotationSoFar();
  if (!rotation) rotation = oneMoveRotationGuess(ds, rs);
  if (!rotation) return;
  const calib::NextMoveOptions options = moveOptions(ds, first, view, z_sum / n, *rotation);
  // The noise as the solve will measure it (displacement_noise.h), once the moves show it: a
  // prediction with the priors alone would promise what a noisier cell cannot give.
  calib::NoiseModel noise = makeSolveOptions(config_).noise;
  if (kept.size() >= 3) {
    const calib::ObservationIndex index = calib::indexObservations(p);
    const calib::NoiseReport measured = calib::measureDisplacementNoise(
        p, index, *rotation, std::vector<char>(p.observations.size(), 1), noise);
    noise.sensor_sigma_mm = measured.sensor.used_mm;
    noise.robot_sigma_mm = measured.robot.used_mm;
  }
  const calib::NextMovePlan plan = calib::planNextMove(p, *rotation, noise, options);
  sayPlan(plan, options, ds);
}

calib::NextMoveOptions AssistSession::moveOptions(const Dataset& ds, const CaptureResult& first, double view,
                                                  double distance_mm, const Eigen::Matrix3d& rotation) const {
  calib::NextMoveOptions options;
  options.lateral_mm.clear();
  for (const double f : {0.25, 0.5, 0.75, 1.0}) {
    if (view >= 10.0) options.lateral_mm.push_back(roundLength(f * view));
  }
  std::sort(options.lateral_mm.begin(), options.lateral_mm.end());
  options.lateral_mm.erase(std::unique(options.lateral_mm.begin(), options.lateral_mm.end()), options.lateral_mm.end());
  options.vertical_mm = {roundLength(0.05 * distance_mm), roundLength(0.1 * distance_mm)};
  options.vertical_mm.erase(std::unique(options.vertical_mm.begin(), options.vertical_mm.end()),
                            options.vertical_mm.end());
  for (const auto& m : first.markers) {
    if (m.valid()) options.working_points_sensor_mm.emplace_back(m.x, m.y, m.z);
  }
  // The error predicted is the whole calibration's with the contacts the touches will advise.
  const std::vector<int> order = touchOrder();
  options.planned_contact_markers.assign(
      order.begin(), order.begin() + std::min<std::ptrdiff_t>(contactsAdvised(), static_cast<std::ptrdiff_t>(order.size())));
  // Only moves that keep the whole board in view (the first capture's view, the rotation so far)
  // and the robot within its travel.
  const View in_view = viewOf(first);
  const Eigen::Matrix3d sensor_R_base = (ds.base_R_tool * rotation).transpose();
  const Eigen::Vector3d origin = ds.captures.front().robot_mm;
  const calib::RobotAxes axes = setup_.robot_axes;
  const std::optional<TravelLimits> travel = options_.travel;
  // The first capture is the session's (stops_), alive while the plan is made.
  const CaptureResult* seen = &first;
  options.feasible = [seen, in_view, sensor_R_base, origin, axes, travel](const Eigen::Vector3d& move) {
    if (travel && !travel->contains(axes.toController(origin + move))) return false;
    return staysInView(*seen, in_view, sensor_R_base, move);
  };
  return options;
}

void AssistSession::sayPlan(const calib::NextMovePlan& plan, const calib::NextMoveOptions& options,
                            const Dataset& ds) {
  const std::size_t planned = options.planned_contact_markers.size();
  const std::string contacts = plan.includes_touches
                                   ? fmt::format("with {} contact{}", planned, planned == 1 ? "" : "s")
                                   : std::string("the rotation's share alone");
  const bool reached = !plan.moves_in_one_plane && plan.working_point_sigma_mm <= options_.target_mm;
  if (!plan.ok && !reached) {
    say_(fmt::format("next: no move of those tried (up to {:.0f} mm across, {:.0f} mm along Z, from capture '{}') keeps "
                     "the board in view{} where no capture stands yet: capture from a stand-off with more room "
                     "around the board, or type `done` (the calibration's error on the board now {} mm, {})",
                     options.lateral_mm.empty() ? 0.0 : options.lateral_mm.back(), options.vertical_mm.back(),
                     ds.captures.front().id, options_.travel ? " and the robot within --travel" : "",
                     sigmaText(plan.working_point_sigma_mm, "{:.3f}"), contacts));
    return;
  }
  if (reached) {
    say_(fmt::format("target reached: the calibration's error on the board {:.3f} mm {} (target {:.3f} mm), "
                     "rotation sigma {:.4f} deg; "
                     "type `done` to go on to the touches (more captures lower it further)",
                     plan.working_point_sigma_mm, contacts, options_.target_mm, plan.rotation_sigma_deg));
    return;
  }
  const calib::MovePrediction& best = plan.candidates[static_cast<std::size_t>(plan.recommended)];
  const Eigen::Vector3d c = setup_.robot_axes.toController(best.move_mm);
  std::string jog;
  int axes = 0, axis = 0;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(c(i)) > 1e-6) {
      ++axes;
      axis = i;
    }
  }
  if (axes == 1) {
    jog = fmt::format("{}{} {:.0f} mm", c(axis) > 0 ? "+" : "-", static_cast<char>('X' + axis), std::abs(c(axis)));
  } else {
    jog = fmt::format("by [{:+.1f}, {:+.1f}, {:+.1f}] mm", c.x(), c.y(), c.z());
  }
  std::string line = fmt::format(
      "next: jog {} from capture '{}' (to robot {}): rotation sigma {} -> {} deg, on the board {} -> {} mm ({})",
      jog, ds.captures.front().id, vec(setup_.robot_axes.toController(best.robot_mm)),
      sigmaText(plan.rotation_sigma_deg, "{:.4f}"), sigmaText(best.rotation_sigma_deg, "{:.4f}"),
      sigmaText(plan.working_point_sigma_mm, "{:.3f}"), sigmaText(best.working_point_sigma_mm, "{:.3f}"), contacts);
  if (plan.moves_in_one_plane && std::isfinite(plan.rotation_sigma_deg)) {
    line += "; the moves so far lie in one plane, which cannot show the robot frame's handedness: this one leaves it";
  }
  // A target the touches' own noise cannot reach: more contacts, not more captures, lower it.
  if (plan.includes_touches && plan.touch_floor_mm >= options_.target_mm) {
    // n contacts leave sqrt(3 / n) c: below the target from n > 3 c^2 / target^2 on.
    const double contact = makeSolveOptions(config_).noise.contact_sigma_mm;
    const double needed = std::floor(3.0 * contact * contact / (options_.target_mm * options_.target_mm) + 1e-9) + 1.0;
    int offered = 0;  // markers the reference capture shows
    for (const auto& m : stops_[keptStops().front()].result.markers) offered += m.valid() ? 1 : 0;
    const int most = std::min(kMaxContactsAdvised, offered);
    line += fmt::format("; the touches alone leave {:.3f} mm {} ({:.3f} mm each), at or above the target {:.3f} mm "
                        "however many captures: ",
                        plan.touch_floor_mm, contacts, contact, options_.target_mm);
    if (needed <= most) {
      line += fmt::format("advise {0} or more (`--contacts {0}`) or a higher target", static_cast<int>(needed));
    } else {
      line += fmt::format("even {} contacts leave {:.3f} mm; set a target above that", most,
                          std::sqrt(3.0 / std::max(1, most)) * contact);
    }
  }
  say_(line);
}

std::optional<Eigen::Vector3d> AssistSession::sensorPosition(int marker, std::size_t* stop) const {
  for (const std::size_t i : keptStops()) {
    for (const auto& m : stops_[i].result.markers) {
      if (m.valid() && m.id == marker) {
        if (stop) *stop = i;
        return Eigen::Vector3d(m.x, m.y, m.z);
      }
    }
  }
  return std::nullopt;
}

void AssistSession::startTouches() {
  const std::vector<std::size_t> kept = keptStops();
  if (std::string why; !touchesCanStart(&why)) {
    say_("not yet: the touches need " + why);
    return;
  }
  phase_ = Phase::touches;
  // The markers to touch: far apart on the board, seen in the reference capture (touchOrder).
  const CaptureResult& ref = stops_[kept.front()].result;
  const int contacts = contactsAdvised();
  advised_ = touchOrder();
  auto names = [&](std::size_t from, std::size_t to) {
    std::string s;
    for (std::size_t i = from; i < std::min(to, advised_.size()); ++i) {
      s += (s.empty() ? "" : ", ") + setup_.board.marker(advised_[i]).toString();
    }
    return s;
  };
  std::string picture;
  if (!options_.picture_dir.empty() && !stops_[kept.front()].result.annotated.empty()) {
    std::error_code ec;
    fs::create_directories(options_.picture_dir, ec);
    const fs::path file = options_.picture_dir / "reference.png";
    // The markers to touch ringed on the annotated picture (pixel (u, v) is where it was): orange
    // for the contacts (C1, C2, ...), yellow for the checks (K1, ...), each with its short tag, and
    // a strip below saying which marker each tag is.
    cv::Mat ringed = stops_[kept.front()].result.annotated.clone();
    const int scale = std::max(1, ringed.cols / 640);
    std::vector<std::pair<std::string, cv::Scalar>> legend;
    for (std::size_t i = 0; i < advised_.size(); ++i) {
      const bool as_contact = i < static_cast<std::size_t>(contacts);
      const cv::Scalar colour = as_contact ? cv::Scalar(0, 140, 255) : cv::Scalar(0, 230, 255);
      const std::string tag = (as_contact ? "C" : "K") + std::to_string(as_contact ? i + 1 : i + 1 - contacts);
      for (const auto& m : ref.markers) {
        if (m.id != advised_[i] || !m.valid()) continue;
        const cv::Point at(static_cast<int>(std::lround(m.u)), static_cast<int>(std::lround(m.v)));
        cv::circle(ringed, at, 9 * scale, cv::Scalar(0, 0, 0), 4 * scale, cv::LINE_AA);
        cv::circle(ringed, at, 9 * scale, colour, 2 * scale, cv::LINE_AA);
        const cv::Point text(at.x + 9 * scale, at.y - 9 * scale);
        cv::putText(ringed, tag, text, cv::FONT_HERSHEY_SIMPLEX, 0.5 * scale, cv::Scalar(0, 0, 0), 3 * scale,
                    cv::LINE_AA);
        cv::putText(ringed, tag, text, cv::FONT_HERSHEY_SIMPLEX, 0.5 * scale, colour, scale, cv::LINE_AA);
      }
      legend.emplace_back(tag + " " + (as_contact ? "contact " : "check ") +
                              setup_.board.marker(advised_[i]).toString(),
                          colour);
    }
    const int line_h = 18 * scale, per_row = 3;
    const int rows = static_cast<int>((legend.size() + per_row - 1) / per_row);
    cv::Mat picture_image(ringed.rows + rows * line_h + 8 * scale, ringed.cols, ringed.type(), cv::Scalar(40, 40, 40));
    ringed.copyTo(picture_image(cv::Rect(0, 0, ringed.cols, ringed.rows)));
    for (std::size_t i = 0; i < legend.size(); ++i) {
      const int row = static_cast<int>(i) / per_row, col = static_cast<int>(i) % per_row;
      const cv::Point at(6 * scale + col * (ringed.cols / per_row), ringed.rows + (row + 1) * line_h);
      cv::putText(picture_image, legend[i].first, at, cv::FONT_HERSHEY_SIMPLEX, 0.42 * scale, legend[i].second, scale,
                  cv::LINE_AA);
    }
    try {
      filters::writeImage(file, picture_image);
      picture = " (ringed with their indices in " + file.filename().string() + ")";
    } catch (const std::exception&) {
      // The picture only helps: the touches' line names the markers anyway.
    }
  }
  const std::string form = setup_.board.pattern == Pattern::charuco ? "ID" : "ROW COL";
  const std::string as_contacts = names(0, static_cast<std::size_t>(contacts));
  const std::string as_checks = names(static_cast<std::size_t>(contacts), advised_.size());
  say_(fmt::format("touches: touch these markers of capture '{}'{} with the TCP: as contacts {}{}. Type "
                   "`contact {} X Y Z` or `check {} X Y Z` with the TCP's position on each, then `done`",
                   stops_[kept.front()].spec.id, picture, as_contacts.empty() ? "(none found)" : as_contacts,
                   as_checks.empty() ? "" : "; as checks " + as_checks, form, form));
}

std::optional<Eigen::Vector3d> AssistSession::predictTouch(int marker,
                                                          const std::optional<Eigen::Matrix3d>& rotation) const {
  std::size_t stop = 0;
  const auto p = sensorPosition(marker, &stop);
  if (!p || touches_.empty()) return std::nullopt;
  if (setup_.mounting == Mounting::eye_to_hand) {
    // The touches' rigid fit (Umeyama, no scale): base_p = R sensor_p + t.
    std::vector<Eigen::Vector3d> src, dst;
    for (const auto& t : touches_) {
      if (const auto q = sensorPosition(setup_.board.index(t.entry.marker))) {
        src.push_back(*q);
        dst.push_back(t.entry.base_mm);
      }
    }
    if (src.size() < 3) return std::nullopt;
    Eigen::Matrix3Xd a(3, src.size()), b(3, dst.size());
    for (std::size_t i = 0; i < src.size(); ++i) {
      a.col(static_cast<Eigen::Index>(i)) = src[i];
      b.col(static_cast<Eigen::Index>(i)) = dst[i];
    }
    const Eigen::Vector3d mean = a.rowwise().mean();
    const Eigen::Matrix3Xd centred = a.colwise() - mean;
    if (Eigen::JacobiSVD<Eigen::Matrix3Xd>(centred).singularValues()(1) < 1.0) return std::nullopt;  // on a line
    const Eigen::Matrix4d t = Eigen::umeyama(a, b, false);
    return (t.topLeftCorner<3, 3>() * *p + t.topRightCorner<3, 1>()).eval();
  }
  if (!rotation) return std::nullopt;
  // (1) of problem.h for each touch gives t; their mean predicts the marker.
  const Eigen::Matrix3d& b = setup_.base_R_tool;
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& touch : touches_) {
    std::size_t k = 0;
    if (const auto q = sensorPosition(setup_.board.index(touch.entry.marker), &k)) {
      t += b.transpose() * (touch.entry.base_mm - stops_[k].spec.robot_mm) - *rotation * *q;
      ++n;
    }
  }
  if (n == 0) return std::nullopt;
  t /= n;
  return (stops_[stop].spec.robot_mm + b * (*rotation * *p + t)).eval();
}

void AssistSession::checkTouch(bool contact, const MarkerRef& marker, const Eigen::Vector3d& controller_mm) {
  const char* kind = contact ? "contact" : "check";
  const Board& board = setup_.board;
  const int id = board.index(marker);
  const Eigen::Vector3d base = setup_.robot_axes.toBase(controller_mm);
  const std::string name = std::string(kind) + " " + marker.toString();
  const std::string untouch = "untouch " + (marker.isId() ? std::to_string(marker.id)
                                                          : std::to_string(marker.row) + " " + std::to_string(marker.col));
  for (const auto& t : touches_) {
    if (t.entry.marker == marker) {
      say_("  problem: " + name + ": that marker is touched already (as a " + (t.contact ? "contact" : "check") +
           "); a marker is touched once: `" + untouch + "` takes the first touch back");
      return;
    }
  }
  const auto seen = sensorPosition(id);
  if (!seen) {
    say_("  problem: " + name + ": no capture saw that marker, so nothing can be checked or solved with it: touch "
         "one the sensor saw (the touches line lists them)");
    return;
  }
  const double limit = std::max(1.0, 0.25 * board.spacing_mm);
  auto accept = [&](const std::string& how) {
    touches_.push_back({contact, TouchEntry{marker, base, 0, std::nullopt, {}, false, Eigen::Matrix3d::Zero()}});
    say_(name + ": " + how);
  };
  const std::string earlier = touches_.size() == 1 ? "the first touch" : "a touch taken before";
  const std::optional<Eigen::Matrix3d> rotation =
      setup_.mounting == Mounting::eye_in_hand ? rotationSoFar() : std::optional<Eigen::Matrix3d>();
  // A position in metres (or inches) sits near the base's origin, far from the robot's stops.
  double robot_norm = 0.0;
  for (const std::size_t i : keptStops()) robot_norm = std::max(robot_norm, stops_[i].spec.robot_mm.norm());
  const auto pred = predictTouch(id, rotation);
  if (!pred) {
    if (robot_norm > 50.0 && base.norm() < 2.0) {
      say_("  problem: " + name + " " + typed(controller_mm) +
           " reads like metres (the robot's stops are hundreds of mm from its origin): give the TCP's position in mm");
      return;
    }
    // With too few touches for a prediction, their distances still must match the captures'.
    for (const auto& t : touches_) {
      const auto q = sensorPosition(board.index(t.entry.marker));
      if (!q) continue;
      const double touched = (base - t.entry.base_mm).norm(), apart = (*seen - *q).norm();
      if (std::abs(touched - apart) <= limit) continue;
      const char* units = std::abs(touched * 1000.0 - apart) <= std::max(limit, 0.03 * apart) ? "metres"
                          : std::abs(touched * 25.4 - apart) <= std::max(limit, 0.03 * apart) ? "inches"
                                                                                               : nullptr;
      if (units) {
        say_(fmt::format("  problem: {} lies {:.4f} from {} {}, where the captures put them {:.1f} mm apart: the "
                         "positions are in {}; give them in mm ({} takes an earlier one back)",
                         name, touched, t.contact ? "contact" : "check", t.entry.marker.toString(), apart, units,
                         "`untouch`"));
      } else {
        say_(fmt::format("  problem: {} lies {:.1f} mm from {} {}, where the captures put them {:.1f} mm apart: a "
                         "wrong marker index or a mistyped position, in this touch or that one; touch it again (or "
                         "`untouch` that one)",
                         name, touched, t.contact ? "contact" : "check", t.entry.marker.toString(), apart));
      }
      return;
    }
    accept(touches_.empty() ? "taken (the first touch: the next ones are checked against it)"
                            : "taken, its distances to the other touches agree with the captures'");
    return;
  }
  const double off = (base - *pred).norm();
  if (off <= limit) {
    accept(fmt::format("agrees with the captures ({:.2f} mm from where they put it)", off));
    return;
  }
  // What the touch fits instead: the units, or another marker.
  for (const double f : {1000.0, 25.4}) {
    if ((setup_.robot_axes.toBase(controller_mm * f) - *pred).norm() <= limit) {
      say_("  problem: " + name + " " + typed(controller_mm) + " reads like " + (f > 100.0 ? "metres" : "inches") +
           ": give the TCP's position in mm");
      return;
    }
  }
  std::optional<int> fits;
  std::set<int> tried;
  for (const std::size_t i : keptStops()) {
    for (const auto& m : stops_[i].result.markers) {
      if (!m.valid() || m.id == id || !tried.insert(m.id).second) continue;
      if (const auto q = predictTouch(m.id, rotation); q && (base - *q).norm() <= limit) fits = m.id;
      if (fits) break;
    }
    if (fits) break;
  }
  if (fits) {
    const MarkerRef other = board.marker(*fits);
    std::string why = "a wrong marker index";
    if (!marker.isId()) {
      const bool cols = other.row == marker.row && other.col == board.cols - 1 - marker.col;
      const bool rows = other.col == marker.col && other.row == board.rows - 1 - marker.row;
      const bool both = other.row == board.rows - 1 - marker.row && other.col == board.cols - 1 - marker.col;
      if (other.row == marker.col && other.col == marker.row) {
        why = "rows and columns swapped";
      } else if (cols) {
        why = "the columns numbered from the other side (column 0 is the image's left in the first capture)";
      } else if (rows) {
        why = "the rows numbered from the other side (row 0 is the image's top in the first capture)";
      } else if (both) {
        why = "the numbering turned by 180 deg (marker [0, 0] is the image's top left in the first capture)";
      }
    }
    say_("  problem: " + name + " is where the captures put marker " + other.toString() + ", not " +
         marker.toString() + ": " + why + " (docs/dataset-format.md, \"Which marker is which\"); type it again");
    return;
  }
  say_(fmt::format("  problem: {} lies {:.1f} mm from where the captures put that marker (more than {:.1f} mm): the "
                   "TCP was not on the marker or the position is mistyped, in this touch or in {} (`untouch` takes a "
                   "touch back); touch it again",
                   name, off, limit, earlier));
}

void AssistSession::finish() {
  const bool fixed = setup_.mounting == Mounting::eye_to_hand;
  int contacts = 0, checks = 0;
  for (const auto& t : touches_) (t.contact ? contacts : checks) += 1;
  const int need = fixed ? 3 : 1;
  if (std::string why; !touchesCanStart(&why)) {
    say_("not yet: the calibration needs " + why);
    return;
  }
  if (contacts < need) {
    say_(fmt::format("not yet: {} contact{}; at least {} {} needed", contacts, contacts == 1 ? "" : "s", need,
                     need == 1 ? "is" : "are"));
    return;
  }
  phase_ = Phase::finished;
  say_(fmt::format("done: {} captures, {} contacts, {} checks", keptStops().size(), contacts, checks));
}

// --- the folder ---

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool isImageExt(const std::string& e) {
  return e == ".png" || e == ".jpg" || e == ".jpeg" || e == ".bmp" || e == ".tif" || e == ".tiff";
}

bool endsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

}  // namespace

CaptureFolderWatcher::CaptureFolderWatcher(fs::path dir, bool depth_maps, int settle_ms)
    : dir_(std::move(dir)), depth_maps_(depth_maps), settle_ms_(settle_ms) {}

void CaptureFolderWatcher::retry(const std::string& id) {
  auto it = offered_.find(id);
  if (it != offered_.end()) {
    retry_[id] = it->second;
    offered_.erase(it);
  }
}

std::vector<std::string> CaptureFolderWatcher::fileNames(const CaptureSpec& spec, const fs::path& dir) {
  std::vector<std::string> names;
  auto add = [&](const fs::path& p) { names.push_back(p.lexically_relative(dir).generic_string()); };
  if (spec.depth) {
    add(*spec.depth);
  } else {
    add(spec.cloud);
  }
  if (spec.image) add(*spec.image);
  return names;
}

std::vector<CaptureSpec> CaptureFolderWatcher::poll(std::vector<std::string>* rewritten) {
  struct Group {
    std::string cloud, depth, image;
    std::vector<std::string> files;
  };
  std::map<std::string, Group> groups;
  std::set<std::string> seen;
  std::set<std::string> settled;  // unchanged for settle_ms_
  std::error_code ec;
  const auto now = fs::file_time_type::clock::now();
  for (fs::directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    const std::string name = it->path().filename().string();
    const std::string ext = lower(it->path().extension().string());
    const std::string stem = it->path().stem().string();
    if (name.empty() || name[0] == '.' || name == "dataset.yaml" || endsWith(name, "~")) continue;
    const std::uintmax_t size = it->file_size(ec);
    if (ec) continue;
    const auto time = it->last_write_time(ec);
    if (ec) continue;
    const std::int64_t mtime = static_cast<std::int64_t>(time.time_since_epoch().count());
    FileState& st = files_[name];
    if (seen.count(name) == 0 && st.size == size && st.mtime == mtime) {
      ++st.steady;
    } else {
      st = {size, mtime, 0};
    }
    seen.insert(name);
    if (now - time >= std::chrono::milliseconds(settle_ms_)) settled.insert(name);
    // Two files for one role (a.pcd and a.ply): the first by name, whatever the folder's order.
    auto take = [&](std::string& role, const std::string& id) {
      if (role.empty() || name < role) role = name;
      groups[id].files.push_back(name);
    };
    if (ext == ".pcd" || ext == ".ply") {
      take(groups[stem].cloud, stem);
    } else if (depth_maps_ && (ext == ".png" || ext == ".tif" || ext == ".tiff") &&
               (endsWith(stem, "_depth") || endsWith(stem, ".depth"))) {
      const std::string id = stem.substr(0, stem.size() - 6);
      take(groups[id].depth, id);
    } else if (isImageExt(ext)) {
      const std::string id = depth_maps_ && endsWith(stem, "_image") ? stem.substr(0, stem.size() - 6) : stem;
      take(groups[id].image, id);
    }
  }
  for (auto it = files_.begin(); it != files_.end();) {
    it = seen.count(it->first) ? std::next(it) : files_.erase(it);
  }
  std::vector<CaptureSpec> ready;
  for (auto& [id, g] : groups) {
    if (g.cloud.empty() && (g.depth.empty() || g.image.empty())) continue;
    std::sort(g.files.begin(), g.files.end());  // the signature must not depend on the folder's order
    bool steady = true;
    std::uint64_t signature = 0;  // unsigned: wraps, never overflows
    for (const auto& f : g.files) {
      const FileState& st = files_[f];
      steady = steady && st.steady >= 1 && st.size > 0 && settled.count(f) > 0;
      signature = signature * 1000003u + static_cast<std::uint64_t>(st.size) * 31u + static_cast<std::uint64_t>(st.mtime);
    }
    if (!steady) continue;
    if (auto o = offered_.find(id); o != offered_.end()) {
      if (o->second != signature && told_[id] != signature && rewritten) {
        rewritten->push_back(id);
        told_[id] = signature;
      }
      continue;
    }
    if (auto r = retry_.find(id); r != retry_.end()) {
      if (r->second == signature) continue;  // unchanged since it could not be read
      retry_.erase(r);
    }
    offered_[id] = signature;
    CaptureSpec spec;
    spec.id = id;
    if (!g.cloud.empty()) {
      spec.cloud = dir_ / g.cloud;
    } else {
      spec.depth = dir_ / g.depth;
    }
    if (!g.image.empty()) spec.image = dir_ / g.image;
    ready.push_back(spec);
  }
  return ready;
}

}  // namespace gantrycal::pipeline
