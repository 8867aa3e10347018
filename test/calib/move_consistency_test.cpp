// Robot moves against what the sensor saw (move_consistency.h): mistakes named, a capture off
// left out, a sensor's own scale not taken for a mistake.
#include "gantrycal/calib/eye_in_hand/hand_eye.h"
#include "gantrycal/calib/eye_in_hand/move_consistency.h"
#include "gantrycal/calib/eye_in_hand/synthetic.h"

#include <catch2/catch.hpp>

#include <string>

using namespace gantrycal::calib;

namespace {

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

MoveConsistency check(const HandEyeProblem& p) {
  return checkMoveConsistency(p, indexObservations(p), std::vector<char>(p.observations.size(), 1), NoiseModel{});
}

}  // namespace

TEST_CASE("consistent moves pass, also with a sensor whose own scale is off", "[calib][moves]") {
  SyntheticScene scene = goodCellScene();
  for (const double scale : {1.0, 0.995, 1.01, 0.97}) {
    scene.sensor_stretch = scale * Eigen::Matrix3d::Identity();
    const MoveConsistency m = check(makeSyntheticProblem(scene, 3));
    INFO("scale " << scale << ": " << m.message);
    CHECK(m.checked);
    CHECK(m.ok);
    CHECK(m.pairs.size() == 3);
  }
  // An anisotropic 0.5 % along the sensor's z with a Z move: a scale, not a mistake.
  SyntheticScene z = withMoves(goodCellScene(), {{60, 0, 0}, {0, 60, 0}, {0, 0, -40}});
  z.sensor_stretch = Eigen::Vector3d(1.0, 1.0, 0.995).asDiagonal();
  CHECK(check(makeSyntheticProblem(z, 3)).ok);
}

TEST_CASE("a robot position mistyped by 2 mm names its capture", "[calib][moves]") {
  const SyntheticScene scene = goodCellScene();
  HandEyeProblem p = makeSyntheticProblem(scene, 4);
  p.robot_mm[2].y() += 2.0;
  const MoveConsistency m = check(p);
  CHECK_FALSE(m.ok);
  REQUIRE(m.off);
  CHECK(*m.off == 2);
  CHECK_FALSE(m.off_droppable);  // 3 captures: the other two cannot give the rotation
  CHECK(contains(m.message, "capture 2"));
  CHECK(contains(m.message, "off by about 2.0"));
  CHECK(contains(m.message, "the robot says 62.00 mm"));
  const SolveResult r = solveHandEye(p);
  CHECK(r.status == Status::inconsistent_moves);
  CHECK(r.concerns.captures == std::vector<int>{2});
  CHECK_FALSE(contains(r.message, "too short"));
}

TEST_CASE("two robot positions swapped among several captures are named", "[calib][moves]") {
  const SyntheticScene scene =
      withMoves(goodCellScene(), {{60, 0, 0}, {0, 60, 0}, {60, 60, 0}, {-40, 30, 0}, {30, -40, 0}});
  HandEyeProblem p = makeSyntheticProblem(scene, 5);
  std::swap(p.robot_mm[1], p.robot_mm[4]);
  const MoveConsistency m = check(p);
  CHECK_FALSE(m.ok);
  REQUIRE(m.swapped);
  CHECK(m.swapped->first == 1);
  CHECK(m.swapped->second == 4);
  CHECK(contains(m.message, "look swapped"));
  const SolveResult r = solveHandEye(p);
  CHECK(r.status == Status::inconsistent_moves);
  CHECK(r.concerns.captures == std::vector<int>{1, 4});
}

TEST_CASE("drop, don't sink: one capture off among six is left out and the rest calibrate", "[calib][moves]") {
  const SyntheticScene scene =
      withMoves(goodCellScene(), {{60, 0, 0}, {0, 60, 0}, {60, 60, 0}, {-40, 30, 0}, {30, -40, 0}});
  HandEyeProblem p = makeSyntheticProblem(scene, 6);
  p.robot_mm[3] += Eigen::Vector3d(2.0, 0.0, 0.0);  // the board nudged, or a typo
  const MoveConsistency m = check(p);
  REQUIRE(m.off);
  CHECK(*m.off == 3);
  CHECK(m.off_droppable);
  CHECK((m.off_by_mm - Eigen::Vector3d(2.0, 0.0, 0.0)).norm() < 0.1);
  const SolveResult r = solveHandEye(p);
  INFO(r.message);
  REQUIRE(r.ok());
  CHECK(r.dropped_captures == std::vector<int>{3});
  REQUIRE_FALSE(r.warnings.empty());
  CHECK(contains(r.warnings.front().message, "capture 3 is left out"));
  CHECK(rotationErrorDeg(r.rotation, scene.tool_R_sensor) < 0.05);
  CHECK((r.translation_mm - scene.tool_t_sensor_mm).norm() < 0.3);
}

TEST_CASE("the published method is not gated by the moves check", "[calib][moves]") {
  HandEyeProblem p = makeSyntheticProblem(goodCellScene(), 7);
  p.robot_mm[2].y() += 2.0;
  SolveOptions paper;
  paper.method = Method::paper;
  CHECK(solveHandEye(p, paper).status != Status::inconsistent_moves);
}
