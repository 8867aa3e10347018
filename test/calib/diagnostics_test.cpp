// Diagnostics before solving: input checks, units, observability of the rotation, gantry axes.
#include "gantrycal/calib/eye_in_hand/hand_eye.h"
#include "gantrycal/calib/angles.h"
#include "gantrycal/calib/eye_in_hand/move_consistency.h"
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/eye_in_hand/synthetic.h"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <string>

using namespace gantrycal::calib;

namespace {

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// A refusal that asks for captures within the view (`limit` says how far it reaches) instead of a
/// move beyond it, and names no robot position out of view.
void requireCapturesWithinView(const SolveResult& r, int min_captures, const std::string& limit,
                               const std::string& action) {
  INFO(r.message);
  CHECK(r.status == Status::degenerate_motion);
  CHECK(r.motion.beyond_view);
  CHECK(r.motion.suggested_captures >= min_captures);
  CHECK(contains(r.message, limit));
  CHECK(contains(r.message, action));
  CHECK_FALSE(contains(r.message, "add a capture moved"));
  CHECK_FALSE(contains(r.message, "(robot ["));
}

/// A problem whose data disagree with themselves (a turned head, a mistyped position): the solve
/// refuses as degenerate motion naming `cause`, and never asks for longer moves, which cannot help.
void requireDisagreementNamed(const HandEyeProblem& problem, const std::string& cause) {
  const SolveResult r = solveHandEye(problem);
  INFO(r.message);
  CHECK(r.status == Status::degenerate_motion);
  CHECK(contains(r.message, cause));
  CHECK_FALSE(contains(r.message, "add a capture"));
}

}  // namespace

TEST_CASE("collinear moves are degenerate motion that names a perpendicular move to add", "[calib][diagnostics]") {
  const SyntheticScene scene = withMoves(goodCellScene(), {{60, 0, 0}, {120, 0, 0}});
  const SolveResult r = solveHandEye(makeSyntheticProblem(scene, 1));
  INFO(r.message);
  CHECK(r.status == Status::degenerate_motion);
  CHECK(r.motion.problem == MotionProblem::collinear);
  CHECK(r.motion.rank == 1);
  CHECK(r.motion.condition > 50.0);
  CHECK(contains(r.message, "collinear"));
  CHECK(contains(r.message, "fewer than 2 directions"));
  CHECK(contains(r.message, "from capture 0"));
  // The move to add: across base X (the most orthogonal base axis is Y or Z), 120 mm long.
  CHECK(std::abs(r.motion.suggested_direction.x()) < 1e-12);
  CHECK(r.motion.suggested_move_mm >= 120.0);
  CHECK((r.motion.suggested_robot_mm - (scene.robot_mm[0] + r.motion.suggested_move_mm * r.motion.suggested_direction)).norm() < 1e-9);
}

TEST_CASE("a missing direction is asked for within the view: a shorter move when the noise allows, else captures",
          "[calib][diagnostics]") {
  const SyntheticScene scene = withMoves(goodCellScene(), {{60, 0, 0}, {120, 0, 0}});
  const HandEyeProblem problem = makeSyntheticProblem(scene, 1);
  REQUIRE(solveHandEye(problem).motion.suggested_move_mm >= 120.0);
  // The board in view for 80 mm only: a move of 80 mm across fixes the rotation at this noise.
  SolveOptions view;
  view.motion.max_move_in_view_mm = 80.0;
  const SolveResult within = solveHandEye(problem, view);
  INFO(within.message);
  REQUIRE(within.motion.problem == MotionProblem::collinear);
  CHECK_FALSE(within.motion.beyond_view);
  CHECK(within.motion.suggested_move_mm == 80.0);
  CHECK(contains(within.message, "add a capture moved 80 mm along base"));
  // A noisy sensor needs more than the view allows: several captures within it instead, no robot
  // position out of view.
  SyntheticScene noisy = scene;
  noisy.sensor_sigma_mm = 3.0;
  view.motion.max_move_in_view_mm = 40.0;
  const SolveResult r = solveHandEye(makeSyntheticProblem(noisy, 1), view);
  REQUIRE(r.motion.problem == MotionProblem::collinear);
  REQUIRE(r.motion.required_move_mm > 40.0);
  requireCapturesWithinView(r, 2, "the board stays in view for about 40 mm", "captures moved up to 40 mm along base");
}

TEST_CASE("two captures at the same position leave fewer than 2 directions", "[calib][diagnostics]") {
  const SyntheticScene scene = withMoves(goodCellScene(), {{0, 60, 0}, {0, 60, 0}});
  const SolveResult r = solveHandEye(makeSyntheticProblem(scene, 2));
  INFO(r.message);
  CHECK(r.status == Status::degenerate_motion);
  CHECK(r.motion.problem == MotionProblem::collinear);
  CHECK(contains(r.message, "base Y"));
  CHECK(r.motion.suggested_direction.y() == 0.0);
}

TEST_CASE("a robot that does not move is degenerate motion", "[calib][diagnostics]") {
  const SyntheticScene scene = withMoves(goodCellScene(), {{0, 0, 0}, {0, 0, 0}});
  const SolveResult r = solveHandEye(makeSyntheticProblem(scene, 3));
  INFO(r.message);
  CHECK(r.status == Status::degenerate_motion);
  CHECK(r.motion.problem == MotionProblem::no_motion);
  CHECK(contains(r.message, "did not move"));
  CHECK(r.units.verdict == UnitsVerdict::not_checked);
}

TEST_CASE("moves too short for the noise are degenerate motion, longer moves or less noise fix it", "[calib][diagnostics]") {
  // 2 mm moves with 0.01 mm noise: the rotation would be known to ~0.3 deg.
  const SyntheticScene short_moves = withMoves(goodCellScene(), {{2, 0, 0}, {0, 2, 0}});
  const SolveResult r = solveHandEye(makeSyntheticProblem(short_moves, 4));
  INFO(r.message);
  CHECK(r.status == Status::degenerate_motion);
  CHECK(r.motion.problem == MotionProblem::too_short);
  CHECK(r.motion.rotation_sigma_deg > 0.1);
  CHECK(contains(r.message, "too short for the measured noise"));
  CHECK(r.motion.suggested_move_mm > 2.0);

  // The same moves with a cell 100x quieter are enough.
  SyntheticScene quiet = short_moves;
  quiet.sensor_sigma_mm = quiet.robot_sigma_mm = 1e-4;
  quiet.contact_sigma_mm = 3e-4;
  SolveOptions options;
  options.noise = {1e-4, 1e-4, 3e-4};
  const SolveResult ok = solveHandEye(makeSyntheticProblem(quiet, 4), options);
  INFO(ok.message);
  CHECK(ok.ok());
}

TEST_CASE("a move that would take the board out of view is not suggested: more captures within it are",
          "[calib][diagnostics]") {
  SyntheticScene noisy = withMoves(goodCellScene(), {{20, 0, 0}, {0, 20, 0}});
  noisy.sensor_sigma_mm = 0.5;
  const HandEyeProblem problem = makeSyntheticProblem(noisy, 5);
  const SolveResult free_view = solveHandEye(problem);
  REQUIRE(free_view.motion.problem == MotionProblem::too_short);
  CHECK_FALSE(free_view.motion.beyond_view);
  const double needed = free_view.motion.suggested_move_mm;
  INFO("needed " << needed);
  REQUIRE(needed > 40.0);
  CHECK(contains(free_view.message, "add a capture moved"));
  // The board stays in view for half that: the move cannot work, captures spread over the view can.
  SolveOptions options;
  options.motion.max_move_in_view_mm = needed / 2.0;
  requireCapturesWithinView(solveHandEye(problem, options), 1, "the board stays in view for about",
                            "captures spread over the view");
}

TEST_CASE("the noise that makes moves too short is the measured one, not only the prior", "[calib][diagnostics]") {
  // 20 mm moves: fine for a 0.01 mm sensor, too short for a 0.5 mm one, even with priors of 0.01.
  const SyntheticScene good = withMoves(goodCellScene(), {{20, 0, 0}, {0, 20, 0}});
  CHECK(solveHandEye(makeSyntheticProblem(good, 5)).ok());
  SyntheticScene noisy = good;
  noisy.sensor_sigma_mm = 0.5;
  const SolveResult r = solveHandEye(makeSyntheticProblem(noisy, 5));
  INFO(r.message);
  CHECK(r.status == Status::degenerate_motion);
  CHECK(r.motion.problem == MotionProblem::too_short);
  CHECK(r.noise.sensor.measured_mm == Approx(0.5).epsilon(0.1));
  // The prior rejected: the measured level with Student's allowance sqrt(nu / (nu - 2)) (noise.h),
  // about 1.003 for the sensor's hundreds of degrees of freedom.
  CHECK(r.noise.sensor.prior_rejected);
  CHECK(r.noise.sensor.used_mm ==
        Approx(r.noise.sensor.measured_mm * std::sqrt(r.noise.sensor.dof / (r.noise.sensor.dof - 2.0))));
  CHECK(r.noise.sensor.used_mm == Approx(r.noise.sensor.measured_mm).epsilon(0.01));
}

TEST_CASE("clouds in metres are a units mismatch that says how to set them", "[calib][diagnostics][units]") {
  HandEyeProblem problem = makeSyntheticProblem(goodCellScene(), 6);
  for (auto& o : problem.observations) o.sensor_mm *= 0.001;
  const SolveResult r = solveHandEye(problem);
  INFO(r.message);
  CHECK(r.status == Status::units_mismatch);
  CHECK(r.units.verdict == UnitsVerdict::cloud_in_metres);
  CHECK(r.units.sensor_to_robot == Approx(0.001).epsilon(0.01));
  CHECK(contains(r.message, "look like metres"));
  CHECK(contains(r.message, "cloud_units: m"));
}

TEST_CASE("sensor displacements 1000x the robot's say mm read as metres or a robot in metres", "[calib][diagnostics][units]") {
  HandEyeProblem problem = makeSyntheticProblem(goodCellScene(), 7);
  HandEyeProblem robot_in_metres = problem;
  for (auto& o : problem.observations) o.sensor_mm *= 1000.0;
  for (auto& r : robot_in_metres.robot_mm) r *= 0.001;
  for (const HandEyeProblem& p : {problem, robot_in_metres}) {
    const SolveResult r = solveHandEye(p);
    INFO(r.message);
    CHECK(r.status == Status::units_mismatch);
    CHECK(r.units.verdict == UnitsVerdict::cloud_in_millimetres_or_robot_in_metres);
    CHECK(contains(r.message, "cloud_units: mm"));
    CHECK(contains(r.message, "robot positions are in metres"));
  }
}

TEST_CASE("a small scale difference is a warning, a large one a mismatch", "[calib][diagnostics][units]") {
  HandEyeProblem problem = makeSyntheticProblem(goodCellScene(), 8);
  HandEyeProblem warn = problem, bad = problem;
  for (auto& o : warn.observations) o.sensor_mm *= 1.03;
  for (auto& o : bad.observations) o.sensor_mm *= 25.4;
  const SolveResult w = solveHandEye(warn);
  CHECK(w.units.verdict == UnitsVerdict::scale_warning);
  CHECK(w.units.ok);
  const SolveResult b = solveHandEye(bad);
  CHECK(b.status == Status::units_mismatch);
  CHECK(b.units.verdict == UnitsVerdict::robot_in_foreign_units);
  CHECK(contains(b.message, "the robot positions look like inches"));
  CHECK(contains(b.message, "multiply every captures[].robot by 25.4"));
  // Centimetres too; a factor no unit has is a mismatch that names none.
  HandEyeProblem cm = problem, odd = problem;
  for (auto& o : cm.observations) o.sensor_mm *= 10.0;
  for (auto& o : odd.observations) o.sensor_mm *= 5.0;
  CHECK(contains(solveHandEye(cm).message, "look like centimetres"));
  const SolveResult o = solveHandEye(odd);
  CHECK(o.units.verdict == UnitsVerdict::mismatch);
  CHECK_FALSE(contains(o.message, "look like"));
}

TEST_CASE("one robot position mistyped at any size is named with its capture, not taken for units",
          "[calib][diagnostics][units]") {
  // 3300 for 330 (a digit typed twice), 33000 (thrice): every pair with that capture is off by a
  // ratio no unit has, and the other captures agree with each other.
  for (const double typed : {3300.0, 33000.0}) {
    INFO(typed);
    HandEyeProblem problem = makeSyntheticProblem(goodCellScene(), 4);
    problem.robot_mm[1].x() = typed;
    const SolveResult r = solveHandEye(problem);
    INFO(r.message);
    CHECK(r.units.verdict == UnitsVerdict::one_capture_off);
    CHECK(r.units.capture == 1);
    CHECK(r.units.sensor_to_robot == Approx(1.0).margin(0.01));
    CHECK(r.status == Status::inconsistent_moves);
    CHECK(contains(r.message, "the robot position of capture 1 is off by about"));
    CHECK_FALSE(contains(r.message, "units"));
  }
}

TEST_CASE("two captures at one robot position the sensor saw apart: one was given the other's",
          "[calib][diagnostics]") {
  HandEyeProblem problem = makeSyntheticProblem(goodCellScene(), 5);
  problem.robot_mm[2] = problem.robot_mm[1];
  const SolveResult r = solveHandEye(problem);
  INFO(r.message);
  CHECK(r.status == Status::inconsistent_moves);
  CHECK(contains(r.message, "capture 1 and capture 2 have the same robot position"));
  CHECK(contains(r.message, "was given the other's robot position"));
  CHECK_FALSE(contains(r.message, "did not move"));
  // Two captures truly taken at one stop (seen at one place) are no mistake.
  const SyntheticScene repeated = withMoves(goodCellScene(), {{60, 0, 0}, {0, 60, 0}, {0, 60, 0}});
  Concerns about;
  const HandEyeProblem same = makeSyntheticProblem(repeated, 6);
  CHECK(sharedRobotPosition(same, indexObservations(same), {}, &about).empty());
}

TEST_CASE("a head turned in one capture is named, not taken for moves too short", "[calib][diagnostics]") {
  HandEyeProblem problem = makeSyntheticProblem(goodCellScene(), 7);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(2.0 * kPi / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (auto& o : problem.observations) {
    if (o.capture == 2) o.sensor_mm = turn * o.sensor_mm;
  }
  const ObservationIndex index = indexObservations(problem);
  const std::vector<char> all(problem.observations.size(), 1);
  const auto turned = turnedCapture(problem, index, all);
  REQUIRE(turned);
  CHECK(turned->capture == 2);
  CHECK(turned->turn_deg == Approx(2.0).margin(0.01));
  CHECK(std::abs(turned->axis_sensor.z()) > 0.999);
  requireDisagreementNamed(problem, "capture 2 sees the board turned 2.00 deg about the sensor's optical axis");
  // Untouched captures: nothing turned; with two captures which one turned cannot be told.
  const HandEyeProblem fine = makeSyntheticProblem(goodCellScene(), 7);
  CHECK_FALSE(turnedCapture(fine, indexObservations(fine), all));
  HandEyeProblem two = makeSyntheticProblem(goodCellScene(2), 7);
  CHECK_FALSE(turnedCapture(two, indexObservations(two), std::vector<char>(two.observations.size(), 1)));
}

TEST_CASE("a robot position 1 mm off among 3 captures: the data disagree, longer moves are not the answer",
          "[calib][diagnostics]") {
  HandEyeProblem problem = makeSyntheticProblem(goodCellScene(), 8);
  problem.robot_mm[1].x() += 1.0;
  requireDisagreementNamed(problem, "far above a gantry's usual 0.01-0.05 mm");
  requireDisagreementNamed(problem, "capture 1 fits worst");
}

TEST_CASE("gantry axis scale and squareness are estimated from >= 3 non-coplanar moves and compensated",
          "[calib][diagnostics][axes]") {
  SyntheticScene scene = withMoves(goodCellScene(), {{80, 0, 0}, {0, 80, 0}, {0, 0, 80}, {-80, 0, 40}, {0, -80, -40}, {60, 60, 0}});
  const double rad = 3.14159265358979 / 180.0;
  // X +500 ppm, Y -300 ppm, Z +200 ppm; Y 0.02 deg off square to X, Z 0.03 deg to X and 0.01 to Y.
  scene.gantry_axes << 1.0005, std::sin(0.02 * rad) * 0.9997, std::sin(0.03 * rad) * 1.0002,
                       0.0, std::cos(0.02 * rad) * 0.9997, std::sin(0.01 * rad) * 1.0002,
                       0.0, 0.0, 1.0002;
  scene.gantry_axes(2, 2) = std::sqrt(1.0002 * 1.0002 - std::pow(scene.gantry_axes(0, 2), 2) - std::pow(scene.gantry_axes(1, 2), 2));
  scene.sensor_sigma_mm = scene.robot_sigma_mm = 0.001;
  scene.contact_sigma_mm = 0.003;
  SolveOptions options;
  options.noise = {0.001, 0.001, 0.003};
  const HandEyeProblem problem = makeSyntheticProblem(scene, 9);

  // The robot is the trusted ruler: the linear error is put on the sensor's side (a full stretch;
  // the two cannot be told apart), and the axes are still estimated and reported from the data as
  // given. (Markers good to 1 um show anisotropy far below the default floor of 0.25 %, which
  // keeps a real pipeline's small depth biases from reading as a stretch.)
  options.sensor_scale.min_anisotropy = 1e-4;
  const SolveResult plain = solveHandEye(problem, options);
  INFO(plain.message);
  REQUIRE(plain.ok());
  CHECK(plain.sensor_correction.applied);
  CHECK(plain.sensor_correction.full);
  REQUIRE(plain.axes.has_value());
  const AxisDiagnostics& a = *plain.axes;
  CHECK(a.scale_error_ppm.x() == Approx(500).margin(30));
  CHECK(a.scale_error_ppm.y() == Approx(-300).margin(30));
  CHECK(a.scale_error_ppm.z() == Approx(200).margin(30));
  // angle(X, Y) - 90 = -0.02 deg (Y leans towards X), and so on.
  CHECK(a.squareness_deg(0) == Approx(-0.02).margin(0.003));
  CHECK(a.squareness_deg(1) == Approx(-0.03).margin(0.003));
  CHECK(a.squareness_deg(2) == Approx(-0.01).margin(0.003));
  CHECK((a.true_from_commanded - scene.gantry_axes).cwiseAbs().maxCoeff() < 5e-5);
  bool warned = false;
  for (const std::string& w : plain.warningMessages()) warned |= contains(w, "gantry whose axes are off");
  CHECK(warned);

  // The rigid model on request: the data disagree with it, and the solve says so.
  SolveOptions rigid = options;
  rigid.sensor_scale.mode = SensorScaleMode::fixed;
  const SolveResult plain_strict = solveHandEye(problem, rigid);
  CHECK(plain_strict.status == Status::sensor_scale_mismatch);
  CHECK(contains(plain_strict.message, "compensate_axes"));

  options.compensate_axes = true;
  options.accept_best_effort = false;
  options.sensor_scale.min_anisotropy = SensorScaleOptions{}.min_anisotropy;
  const SolveResult fixed = solveHandEye(problem, options);
  INFO(fixed.message);
  REQUIRE(fixed.ok());
  CHECK(fixed.axes_compensated);
  CHECK_FALSE(fixed.best_effort);
  CHECK_FALSE(fixed.sensor_correction.applied);
  CHECK(fixed.check_mean_mm < 0.02);
  CHECK(rotationErrorDeg(fixed.rotation, scene.tool_R_sensor) < 0.002);
  CHECK((fixed.translation_mm - scene.tool_t_sensor_mm).norm() < 0.02);
}

TEST_CASE("axes are not estimated from coplanar moves", "[calib][diagnostics][axes]") {
  SolveOptions options;
  options.compensate_axes = true;
  const SolveResult r = solveHandEye(makeSyntheticProblem(goodCellScene(5), 10), options);
  REQUIRE(r.ok());
  CHECK_FALSE(r.axes.has_value());
  CHECK_FALSE(r.axes_compensated);
  bool said = false;
  for (const std::string& w : r.warningMessages()) said |= contains(w, "do not span three directions");
  CHECK(said);
}

TEST_CASE("too few captures, shared markers or contacts are insufficient data", "[calib][diagnostics]") {
  HandEyeProblem problem = makeSyntheticProblem(goodCellScene(), 11);
  HandEyeProblem two = problem;
  two.robot_mm.resize(2);
  two.observations.erase(std::remove_if(two.observations.begin(), two.observations.end(),
                                        [](const MarkerObservation& o) { return o.capture >= 2; }),
                         two.observations.end());
  const SolveResult r2 = solveHandEye(two);
  CHECK(r2.status == Status::insufficient_data);
  CHECK(contains(r2.message, "at least 3 captures"));

  HandEyeProblem lonely = problem;  // capture 2 sees other markers than 0 and 1
  for (auto& o : lonely.observations) {
    if (o.capture == 2) o.marker += 1000;
  }
  const SolveResult rl = solveHandEye(lonely);
  CHECK(rl.status == Status::insufficient_data);
  CHECK(contains(rl.message, "no marker of capture 2 is seen in another capture"));

  HandEyeProblem no_contacts = problem;
  no_contacts.contacts.clear();
  CHECK(solveHandEye(no_contacts).status == Status::insufficient_data);
}

TEST_CASE("malformed problems are invalid input, never a crash", "[calib][diagnostics]") {
  const HandEyeProblem problem = makeSyntheticProblem(goodCellScene(), 12);
  HandEyeProblem bad_capture = problem, nan = problem, duplicate = problem, bad_weight = problem,
                 bad_tool = problem;
  bad_capture.observations[5].capture = 7;
  nan.observations[3].sensor_mm.x() = std::numeric_limits<double>::quiet_NaN();
  duplicate.observations.push_back(duplicate.observations[0]);
  bad_weight.observations[1].weight = 0.0;
  bad_tool.base_R_tool(0, 0) = 2.0;
  for (const HandEyeProblem& p : {bad_capture, nan, duplicate, bad_weight, bad_tool}) {
    const SolveResult r = solveHandEye(p);
    INFO(r.message);
    CHECK(r.status == Status::invalid_input);
    CHECK_FALSE(r.message.empty());
  }
  CHECK(contains(solveHandEye(duplicate).message, "observed twice in capture 0"));
  CHECK(solveHandEye(HandEyeProblem{}).status == Status::insufficient_data);
}

TEST_CASE("a sensor whose points shear with depth is named from the moves' linear map, not as the robot",
          "[calib][diagnostics][axes]") {
  // A principal point 20 px off at fx 530 moves x by -20 / 530 mm per mm of z (diagnostics.h).
  const double k = -20.0 / 530.0;
  SyntheticScene scene = withMoves(goodCellScene(), {{60, 0, 0}, {0, 60, 0}, {0, 0, 40}, {30, 30, 80}});
  scene.sensor_stretch(0, 2) = k;
  const HandEyeProblem problem = makeSyntheticProblem(scene, 21);
  const SolveResult r = solveHandEye(problem);
  INFO(r.message);
  CHECK_FALSE(r.ok());
  REQUIRE(r.depth_shear.has_value());
  CHECK(r.depth_shear->x() == Approx(k).margin(0.001));
  CHECK(r.depth_shear->y() == Approx(0.0).margin(0.001));
  CHECK(r.depth_shear_explains);  // five captures: the linear map leaves the robot's noise
  CHECK(contains(r.message, "the sensor's points shear with depth"));
  CHECK(contains(r.message, "principal point off"));
  CHECK(r.concerns.captures.empty());  // no capture is blamed
  REQUIRE(r.axes.has_value());
  // The sensor's side of the map: N = I but for N(0, 2); its robot side reads as Z off square.
  CHECK((r.axes->sensor_side - scene.sensor_stretch).cwiseAbs().maxCoeff() < 2e-3);
  CHECK(std::hypot(r.axes->squareness_deg(1), r.axes->squareness_deg(2)) ==
        Approx(std::atan(std::abs(k)) * kDegPerRad).margin(0.1));

  // Four captures: the map fits any data exactly, a mistyped robot position as well; said so.
  SyntheticScene four = withMoves(goodCellScene(), {{60, 0, 0}, {0, 60, 0}, {0, 0, 40}});
  four.sensor_stretch(1, 2) = k;
  const SolveResult r4 = solveHandEye(makeSyntheticProblem(four, 22));
  INFO(r4.message);
  CHECK(r4.status == Status::degenerate_motion);
  REQUIRE(r4.depth_shear.has_value());
  CHECK(r4.depth_shear->y() == Approx(k).margin(0.002));
  CHECK_FALSE(r4.depth_shear_explains);
  CHECK(contains(r4.message, "Likely, in order: the sensor's points shear with depth"));
  CHECK(contains(r4.message, "a mistyped robot position fits as well"));

  // Four captures, the board pushed 1.5 mm before the Z capture: the shear may be named, but
  // never alone -- the board and the robot positions stay among the causes.
  HandEyeProblem pushed = makeSyntheticProblem(withMoves(goodCellScene(), {{60, 0, 0}, {0, 60, 0}, {0, 0, 40}}), 25);
  for (auto& o : pushed.observations) {
    if (o.capture == 3) o.sensor_mm.x() += 1.5;
  }
  const SolveResult rp = solveHandEye(pushed);
  INFO(rp.message);
  CHECK_FALSE(rp.ok());
  CHECK_FALSE(rp.depth_shear_explains);
  if (rp.depth_shear) CHECK((contains(rp.message, "the board moved") || contains(rp.message, "the board did not move")));

  // A rigid sensor: no shear named, whatever the moves (and a robot 1.5 mm off in one of five
  // captures is that capture, not a shear).
  const SolveResult rigid = solveHandEye(makeSyntheticProblem(withMoves(goodCellScene(), {{60, 0, 0}, {0, 60, 0}, {0, 0, 40}, {30, 30, 80}}), 21));
  CHECK(rigid.ok());
  CHECK_FALSE(rigid.depth_shear.has_value());
  HandEyeProblem typo = makeSyntheticProblem(withMoves(goodCellScene(), {{60, 0, 0}, {0, 60, 0}, {0, 0, 40}, {30, 30, 80}}), 23);
  typo.robot_mm[3].x() += 1.5;
  const SolveResult rt = solveHandEye(typo);
  INFO(rt.message);
  CHECK_FALSE(rt.depth_shear.has_value());
  CHECK_FALSE(contains(rt.message, "shear"));
}

TEST_CASE("moves in one plane with a robot noisier than a gantry's ask for a move along Z", "[calib][diagnostics]") {
  SyntheticScene scene = goodCellScene();
  scene.robot_sigma_mm = 0.09;  // measured above the usual 0.05 mm, not so far that the data disagree
  const SolveResult r = solveHandEye(makeSyntheticProblem(scene, 24));
  INFO(r.message);
  REQUIRE(r.status == Status::degenerate_motion);
  REQUIRE(r.motion.problem == MotionProblem::too_short);
  CHECK(r.noise.robot.estimate_mm > 0.05);
  CHECK(contains(r.message, "add two captures moved along Z by different lengths"));
  // At a gantry's usual noise the moves are what is short: no such hint.
  SyntheticScene usual = goodCellScene(3, 20.0);
  usual.robot_sigma_mm = 0.03;
  const SolveResult ru = solveHandEye(makeSyntheticProblem(usual, 24));
  INFO(ru.message);
  REQUIRE(ru.status == Status::degenerate_motion);
  REQUIRE(ru.motion.problem == MotionProblem::too_short);
  REQUIRE(ru.noise.robot.estimate_mm <= 0.05);
  CHECK(contains(ru.message, "add a capture moved"));
  CHECK_FALSE(contains(ru.message, "along Z by different lengths"));
}
