// The robot's frame against the sensor's (handedness.h, move_consistency.h): a robot frame that
// counts one axis the other way is refused, whether the moves span 3 directions or lie in one
// plane, and never taken for swapped captures; a right-handed frame, however turned, passes.
#include "gantrycal/calib/eye_in_hand/hand_eye.h"
#include "gantrycal/calib/eye_in_hand/handedness.h"
#include "gantrycal/calib/eye_in_hand/synthetic.h"
#include "gantrycal/calib/robot_axes.h"

#include <catch2/catch.hpp>

#include <string>

using namespace gantrycal::calib;

namespace {

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// The problem as a controller counting its axes `axes` reports it: every robot position and
/// touch p written as M^T p.
HandEyeProblem inControllerAxes(HandEyeProblem p, const RobotAxes& axes) {
  for (Eigen::Vector3d& r : p.robot_mm) r = axes.toController(r);
  for (TouchedMarker& t : p.contacts) t.base_mm = axes.toController(t.base_mm);
  for (TouchedMarker& t : p.checks) t.base_mm = axes.toController(t.base_mm);
  return p;
}

RobotAxes axesOf(std::vector<std::string> entries) {
  const auto a = parseRobotAxes(entries);
  REQUIRE(a);
  return *a;
}

}  // namespace

TEST_CASE("robot_axes: parsed, mapped both ways, refused when malformed", "[calib][handedness]") {
  const RobotAxes z_down = axesOf({"x", "y", "-z"});
  CHECK(z_down.toString() == "[x, y, -z]");
  CHECK(z_down.leftHanded());
  CHECK_FALSE(z_down.identity());
  const Eigen::Vector3d c(270, 370, -347);
  CHECK(z_down.toBase(c).isApprox(Eigen::Vector3d(270, 370, 347)));
  CHECK(z_down.toController(z_down.toBase(c)).isApprox(c));
  const RobotAxes swapped = axesOf({"Y", " x", "+z"});  // case, blanks and '+' accepted
  CHECK(swapped.toString() == "[y, x, z]");
  CHECK(swapped.toBase(Eigen::Vector3d(1, 2, 3)).isApprox(Eigen::Vector3d(2, 1, 3)));
  CHECK(swapped.leftHanded());
  CHECK_FALSE(axesOf({"-x", "-y", "z"}).leftHanded());  // a turn of 180 deg about z
  CHECK(axesOf({"x", "y", "z"}).identity());
  std::string why;
  CHECK_FALSE(parseRobotAxes({"x", "x", "z"}, &why));
  CHECK(contains(why, "named twice"));
  CHECK_FALSE(parseRobotAxes({"x", "y"}, &why));
  CHECK(contains(why, "expected 3 entries"));
  CHECK_FALSE(parseRobotAxes({"x", "y", "w"}, &why));
  CHECK(contains(why, "entry 3 is 'w'"));
  CHECK_FALSE(parseRobotAxes({"x", "y", "--z"}, &why));
}

TEST_CASE("a left-handed robot frame with moves in 3 directions is refused as a mirror, naming the axis",
          "[calib][handedness]") {
  // Moves of different lengths: no swap of two captures is a mirror of them.
  const SyntheticScene scene = withMoves(goodCellScene(4), {{60, 0, 0}, {0, 45, 0}, {0, 0, 40}});
  const HandEyeProblem truth = makeSyntheticProblem(scene, 11);
  REQUIRE(solveHandEye(truth).ok());
  struct Case {
    std::vector<std::string> axes;
    const char* names;
  };
  for (const Case& c : {Case{{"x", "y", "-z"}, "Z axis counts downwards"},
                        Case{{"x", "-y", "z"}, "X or Y axis counts the other way"},
                        Case{{"-x", "y", "z"}, "X or Y axis counts the other way"}}) {
    INFO(c.names);
    const HandEyeProblem p = inControllerAxes(truth, axesOf(c.axes));
    const SolveResult r = solveHandEye(p);
    INFO(r.message);
    CHECK(r.status == Status::mirrored_frame);
    CHECK(isBadInput(r.status));
    CHECK(r.moves.mirrored);
    CHECK_FALSE(r.moves.swapped);
    CHECK(contains(r.message, "mirror image of what the sensor saw"));
    CHECK(contains(r.message, c.names));
    CHECK_FALSE(contains(r.message, "swapped"));
  }
  // Right-handed, however turned: solved, and the result is the truth in that frame.
  const RobotAxes turned = axesOf({"-x", "-y", "z"});
  const SolveResult r = solveHandEye(inControllerAxes(truth, turned));
  REQUIRE(r.ok());
  CHECK(r.handedness_from_moves);
  const Eigen::Matrix3d expected = turned.baseFromController().transpose() * scene.tool_R_sensor;
  CHECK(rotationErrorDeg(r.rotation, expected) < 0.05);
}

TEST_CASE("a left-handed robot frame with moves in one plane is refused from the head's side of the board",
          "[calib][handedness]") {
  const SyntheticScene scene = goodCellScene(3);
  const HandEyeProblem truth = makeSyntheticProblem(scene, 12);
  const SolveResult good = solveHandEye(truth);
  REQUIRE(good.ok());
  CHECK_FALSE(good.handedness_from_moves);
  CHECK(good.head_side.checked);
  CHECK(good.head_side.ok);
  CHECK(good.head_side.tcp_mm > 300.0);  // the head ~345 mm above the board
  CHECK(good.head_side.sensor_looks_down);
  // Every left-handed signed permutation of the axes.
  struct Case {
    std::vector<std::string> axes;
    const char* names;
  };
  for (const Case& c : {Case{{"x", "y", "-z"}, "Z axis counts downwards"},
                        Case{{"x", "-y", "z"}, "X or Y axis counts the other way"},
                        Case{{"-x", "y", "z"}, "X or Y axis counts the other way"},
                        Case{{"y", "x", "z"}, "X or Y axis counts the other way"},
                        Case{{"-x", "-y", "-z"}, "Z axis counts downwards"},
                        Case{{"z", "y", "x"}, "mirrored against the sensor's camera frame"},
                        Case{{"x", "z", "y"}, "mirrored against the sensor's camera frame"}}) {
    const HandEyeProblem p = inControllerAxes(truth, axesOf(c.axes));
    const SolveResult r = solveHandEye(p);
    INFO(axesOf(c.axes).toString() << ": " << r.message);
    CHECK(r.status == Status::mirrored_frame);
    CHECK_FALSE(r.head_side.ok);
    CHECK(r.head_side.tcp_mm < -300.0);
    CHECK(contains(r.message, "mm behind the board"));
    CHECK(contains(r.message, c.names));
    CHECK(contains(r.message, "robot_axes"));
  }
  // Declared, the same data solve to the truth (the loader converts: base = M * controller).
  for (const auto& entries : {std::vector<std::string>{"x", "y", "-z"}, std::vector<std::string>{"y", "x", "z"}}) {
    const RobotAxes axes = axesOf(entries);
    HandEyeProblem p = inControllerAxes(truth, axes);
    for (Eigen::Vector3d& r : p.robot_mm) r = axes.toBase(r);
    for (TouchedMarker& t : p.contacts) t.base_mm = axes.toBase(t.base_mm);
    for (TouchedMarker& t : p.checks) t.base_mm = axes.toBase(t.base_mm);
    const SolveResult r = solveHandEye(p);
    REQUIRE(r.ok());
    CHECK(rotationErrorDeg(r.rotation, good.rotation) < 1e-9);
    CHECK((r.translation_mm - good.translation_mm).norm() < 1e-9);
  }
}

TEST_CASE("the head's side of the board: a TCP at the board passes, one behind it by the margin does not",
          "[calib][handedness]") {
  const SyntheticScene scene = goodCellScene(3);
  const HandEyeProblem p = makeSyntheticProblem(scene, 13);
  const std::vector<char> use(p.observations.size(), 1);
  const HeadSide truth = checkHeadSide(p, use, scene.tool_R_sensor, scene.tool_t_sensor_mm);
  REQUIRE(truth.checked);
  REQUIRE(truth.ok);
  // Move the TCP along the board's normal (the tool's z here: the sensor looks down) until it
  // lies tcp_mm - d above the board.
  const Eigen::Vector3d normal_in_tool(0, 0, 1);
  const double d_tcp = truth.tcp_mm;
  const double margin = std::max(HeadSideOptions{}.margin_mm, HeadSideOptions{}.margin_relative * truth.sensor_mm);
  auto sideWith = [&](double tcp_above_board_mm) {
    // t' = t + k n puts the TCP at -R^T t' in the sensor frame: k along -n in the tool frame.
    const Eigen::Vector3d t = scene.tool_t_sensor_mm + (d_tcp - tcp_above_board_mm) * normal_in_tool;
    return checkHeadSide(p, use, scene.tool_R_sensor, t);
  };
  CHECK(truth.decisive);                   // ~345 mm in front: a mirror would put it as far behind
  CHECK(headSideUndecided(truth).empty());
  CHECK(sideWith(0.0).ok);                 // the tool tip on the board
  CHECK(sideWith(-0.8 * margin).ok);       // within the margin
  // Within the margin in front of it, or on it: a mirror would put it within the margin behind,
  // which passes too, so the side tells nothing.
  for (const double above : {0.0, 0.8 * margin, -0.8 * margin}) {
    const HeadSide near = sideWith(above);
    INFO(above);
    CHECK(near.ok);
    CHECK_FALSE(near.decisive);
    CHECK(near.near_tcp_mm == Approx(above).margin(0.5));
    CHECK(near.near_margin_mm == Approx(margin).margin(1.0));
    CHECK_THAT(headSideUndecided(near),
               Catch::Matchers::Contains("the TCP is within the margin of the board's plane at every capture") &&
                   Catch::Matchers::Contains(above >= 0.0 ? "in front of it, at capture" : "behind it, at capture") &&
                   Catch::Matchers::Contains("a mirrored frame would put it as far on the other side"));
  }
  CHECK(sideWith(1.5 * margin).decisive);
  const HeadSide behind = sideWith(-1.5 * margin);
  CHECK_FALSE(behind.ok);
  CHECK_FALSE(behind.decisive);
  CHECK(behind.tcp_mm == Approx(-1.5 * margin).margin(0.5));
  // Markers on one line or fewer than 3: nothing to check.
  HandEyeProblem line = p;
  line.observations.resize(2);
  const HeadSide none = checkHeadSide(line, std::vector<char>(2, 1), scene.tool_R_sensor, scene.tool_t_sensor_mm);
  CHECK_FALSE(none.checked);
  CHECK_FALSE(none.decisive);
  CHECK_THAT(headSideUndecided(none), Catch::Matchers::Contains("no capture sees 3 markers off one line"));
  // One row of markers with sensor noise across it: no plane (its normal would be arbitrary).
  HandEyeProblem row = p;
  row.observations.clear();
  for (const MarkerObservation& o : p.observations) {
    if (o.capture == 0 && o.marker < scene.cols) row.observations.push_back(o);
  }
  REQUIRE(row.observations.size() >= 3);
  for (std::size_t i = 0; i < row.observations.size(); ++i) {
    row.observations[i].sensor_mm += Eigen::Vector3d(0.0, (i % 2 == 0 ? 0.1 : -0.1), 0.0);
  }
  CHECK_FALSE(checkHeadSide(row, std::vector<char>(row.observations.size(), 1), scene.tool_R_sensor,
                            scene.tool_t_sensor_mm).checked);
}

TEST_CASE("the head's side of the board: a TCP at the board's height when capturing cannot show a mirror, said",
          "[calib][handedness]") {
  // The TCP 8 mm above the board at every capture (a tool as long as the sensor's standoff).
  SyntheticScene scene = goodCellScene(3);
  const double drop = scene.robot_mm.front().z() - 4.0 - 8.0;
  scene.tool_t_sensor_mm.z() += drop;
  for (Eigen::Vector3d& r : scene.robot_mm) r.z() -= drop;
  const HandEyeProblem truth = makeSyntheticProblem(scene, 14);
  const SolveResult good = solveHandEye(truth);
  INFO(good.message);
  REQUIRE(good.ok());
  CHECK(good.head_side.ok);
  CHECK_FALSE(good.head_side.decisive);
  bool said = false;
  for (const Warning& w : good.warnings) {
    said |= w.kind == WarningKind::handedness_unverified && contains(w.message, "within the margin of the board's plane");
  }
  CHECK(said);
  // Its mirror fits as well: not refused, and not claimed either (the same warning).
  const SolveResult mirrored = solveHandEye(inControllerAxes(truth, axesOf({"x", "y", "-z"})));
  INFO(mirrored.message);
  REQUIRE(mirrored.ok());
  CHECK_FALSE(mirrored.head_side.decisive);
  said = false;
  for (const Warning& w : mirrored.warnings) said |= w.kind == WarningKind::handedness_unverified;
  CHECK(said);
}

TEST_CASE("moves mirrored with one capture alone out of the others' plane: that capture's position is named too",
          "[calib][handedness]") {
  // Four captures in one plane and one moved along Z: the Z move reversed (a typo) is the mirror.
  const SyntheticScene scene =
      withMoves(goodCellScene(5), {{60, 0, 0}, {0, 45, 0}, {40, 40, 0}, {0, 0, 30}});
  HandEyeProblem typo = makeSyntheticProblem(scene, 15);
  typo.robot_mm[4].z() -= 60.0;  // recorded 30 mm below where it was, not 30 above
  const SolveResult r = solveHandEye(typo);
  INFO(r.message);
  CHECK(r.status == Status::mirrored_frame);
  CHECK(contains(r.message, "mirror image of what the sensor saw"));
  CHECK(contains(r.message, "or else the robot position of capture 4 is off: it is the only capture out of the "
                            "others' plane"));
  // Four captures, each alone out of the plane of the other three: all named.
  HandEyeProblem four = makeSyntheticProblem(withMoves(goodCellScene(4), {{60, 0, 0}, {0, 45, 0}, {0, 0, 40}}), 16);
  four.robot_mm[3].z() -= 80.0;
  const SolveResult f = solveHandEye(four);
  INFO(f.message);
  CHECK(f.status == Status::mirrored_frame);
  CHECK(contains(f.message, "or else one robot position is off: with 4 captures any one of them reflected"));
}
