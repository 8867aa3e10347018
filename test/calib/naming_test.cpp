// Structured diagnostics: what a failure concerns is in the result by index, and the message
// names it the way the caller's Naming says (the pipeline: capture ids, [row, col], contacts[i]).
#include "gantrycal/calib/eye_in_hand/hand_eye.h"
#include "gantrycal/calib/eye_in_hand/synthetic.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

using namespace gantrycal::calib;

namespace {

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

SolveOptions named() {
  SolveOptions options;
  options.naming.capture = [](int k) { return "capture '" + std::string(1, static_cast<char>('a' + k)) + "'"; };
  options.naming.marker = [](int id) { return "marker #" + std::to_string(id); };
  options.naming.contact = [](int c) { return "contacts[" + std::to_string(c) + "]"; };
  options.naming.check = [](int c) { return "checks[" + std::to_string(c) + "]"; };
  return options;
}

}  // namespace

TEST_CASE("an empty Naming spells indices as calib always did", "[calib][naming]") {
  const Naming naming;
  CHECK(naming.ofCapture(3) == "capture 3");
  CHECK(naming.ofMarker(17) == "marker 17");
  CHECK(naming.ofContact(2) == "contact 2");
  CHECK(naming.ofCheck(0) == "check 0");
  Naming partial;
  partial.marker = [](int id) { return "marker [" + std::to_string(id / 9) + ", " + std::to_string(id % 9) + "]"; };
  CHECK(partial.ofMarker(54) == "marker [6, 0]");
  CHECK(partial.ofCapture(1) == "capture 1");
}

TEST_CASE("invalid input names the observation through the Naming and records it by index", "[calib][naming]") {
  const HandEyeProblem problem = makeSyntheticProblem(goodCellScene(), 12);
  HandEyeProblem duplicate = problem;
  duplicate.observations.push_back(duplicate.observations[0]);
  const MarkerObservation& twice = duplicate.observations[0];
  const SolveResult r = solveHandEye(duplicate, named());
  INFO(r.message);
  CHECK(r.status == Status::invalid_input);
  CHECK(r.message == "marker #" + std::to_string(twice.marker) + " is observed twice in capture 'a'");
  CHECK(r.concerns.markers == std::vector<int>{twice.marker});
  CHECK(r.concerns.captures == std::vector<int>{twice.capture});

  HandEyeProblem nan_contact = problem;
  nan_contact.contacts[1].base_mm.y() = std::nan("");
  const SolveResult rc = solveHandEye(nan_contact, named());
  CHECK(rc.message == "contacts[1]: base position is not finite");
  CHECK(rc.concerns.contacts == std::vector<int>{1});
  CHECK(rc.concerns.captures.empty());

  HandEyeProblem bad_weight = problem;
  bad_weight.observations[4].weight = -1.0;
  const SolveResult rw = solveHandEye(bad_weight, named());
  CHECK(rw.concerns.observation == 4);
  CHECK(contains(rw.message, "observation 4 (capture '"));
  CHECK(contains(rw.message, "marker #"));
}

TEST_CASE("captures that share no marker are recorded and named", "[calib][naming]") {
  HandEyeProblem problem = makeSyntheticProblem(goodCellScene(4), 11);
  for (auto& o : problem.observations) {
    if (o.capture == 3) o.marker += 1000;
  }
  const SolveResult r = solveHandEye(problem, named());
  REQUIRE(r.ok());
  CHECK(r.unshared_captures == std::vector<int>{3});
  bool said = false;
  for (const std::string& w : r.warningMessages()) said |= contains(w, "no marker of capture 'd' is seen in another capture");
  CHECK(said);

  for (auto& o : problem.observations) {
    if (o.capture == 2) o.marker += 2000;
  }
  const SolveResult two = solveHandEye(problem, named());
  CHECK(two.status == Status::insufficient_data);
  CHECK(two.concerns.captures == std::vector<int>{2, 3});
  CHECK(contains(two.message, "no marker of capture 'c', capture 'd' is seen in another capture"));
}

TEST_CASE("degenerate motion names the capture to move from and records it", "[calib][naming]") {
  SyntheticScene scene = goodCellScene();
  scene.robot_mm = {scene.robot_mm[0], scene.robot_mm[0] + Eigen::Vector3d(60, 0, 0),
                    scene.robot_mm[0] + Eigen::Vector3d(120, 0, 0)};
  const SolveResult r = solveHandEye(makeSyntheticProblem(scene, 1), named());
  INFO(r.message);
  REQUIRE(r.status == Status::degenerate_motion);
  CHECK(contains(r.message, "from capture '" + std::string(1, static_cast<char>('a' + r.motion.suggested_from_capture)) + "'"));
  CHECK(r.concerns.captures == std::vector<int>{r.motion.suggested_from_capture});
  CHECK_FALSE(contains(r.message, "from capture 0"));
}

TEST_CASE("no consensus records the contacts and names them with their markers", "[calib][naming]") {
  HandEyeProblem problem = makeSyntheticProblem(goodCellScene(), 21);
  // Every contact off by 1 mm in a different direction: no two agree.
  const Eigen::Vector3d offsets[4] = {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  for (int c = 0; c < 4; ++c) problem.contacts[c].base_mm += offsets[c];
  const SolveResult r = solveHandEye(problem, named());
  INFO(r.message);
  REQUIRE(r.status == Status::no_contact_consensus);
  CHECK(r.concerns.contacts == std::vector<int>{0, 1, 2, 3});
  for (int c = 0; c < 4; ++c) {
    CHECK(contains(r.message, "contacts[" + std::to_string(c) + "] (marker #" +
                                  std::to_string(problem.contacts[c].marker) + ")"));
  }
  CHECK_FALSE(contains(r.message, "contact 0"));
}

TEST_CASE("a units failure is a verdict, not only text", "[calib][naming][units]") {
  HandEyeProblem problem = makeSyntheticProblem(goodCellScene(), 5);
  for (auto& o : problem.observations) o.sensor_mm *= 0.001;  // the cloud in metres
  const SolveResult r = solveHandEye(problem, named());
  CHECK(r.status == Status::units_mismatch);
  CHECK(r.units.verdict == UnitsVerdict::cloud_in_metres);
  CHECK_FALSE(r.units.ok);
  CHECK(r.units.sensor_to_robot == Approx(0.001).epsilon(0.01));
  CHECK(r.concerns.empty());
}

TEST_CASE("the published method's warnings name its captures through the Naming", "[calib][naming][paper]") {
  SolveOptions options = named();
  options.method = Method::paper;
  const SolveResult r = solveHandEye(makeSyntheticProblem(goodCellScene(4), 3), options);
  REQUIRE(r.ok());
  bool said = false;
  for (const std::string& w : r.warningMessages()) {
    said |= w == "method paper uses capture 'a' (reference), capture 'b' and capture 'c' only for the rotation";
  }
  CHECK(said);

  SyntheticScene scene = goodCellScene();
  scene.robot_mm[2] = scene.robot_mm[0] + 2.0 * (scene.robot_mm[1] - scene.robot_mm[0]);  // parallel moves
  const SolveResult parallel = solveHandEye(makeSyntheticProblem(scene, 3), options);
  CHECK(parallel.status == Status::degenerate_motion);
  bool named_parallel = false;
  for (const std::string& w : parallel.warningMessages()) {
    named_parallel |= w == "method paper: the moves of capture 'b' and capture 'c' from capture 'a' are parallel or zero";
  }
  CHECK(named_parallel);
}

TEST_CASE("checks not seen are named through the Naming", "[calib][naming]") {
  HandEyeProblem problem = makeSyntheticProblem(goodCellScene(), 8);
  REQUIRE_FALSE(problem.checks.empty());
  problem.checks[0].marker = 5000;  // seen in no capture
  const SolveResult r = solveHandEye(problem, named());
  REQUIRE(r.ok());
  CHECK(r.checks[0].captures == 0);
  bool said = false;
  for (const std::string& w : r.warningMessages()) said |= w == "checks[0] (marker #5000) is not seen in any capture and is not evaluated";
  CHECK(said);
}
