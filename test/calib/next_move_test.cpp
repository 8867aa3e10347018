// The next move to capture (calib/eye_in_hand/next_move.h): the plan's predictions against the
// problems the moves would really make, and against the errors of the solves that follow them.
#include "gantrycal/calib/eye_in_hand/next_move.h"
#include "gantrycal/calib/angles.h"
#include "gantrycal/calib/eye_in_hand/hand_eye.h"
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/eye_in_hand/refinement.h"
#include "gantrycal/calib/eye_in_hand/synthetic.h"

#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <cmath>

using namespace gantrycal::calib;

namespace {

NoiseModel sceneNoise(const SyntheticScene& scene) {
  NoiseModel noise;
  noise.sensor_sigma_mm = scene.sensor_sigma_mm;
  noise.robot_sigma_mm = scene.robot_sigma_mm;
  noise.contact_sigma_mm = scene.contact_sigma_mm;
  return noise;
}

/// The rotation's sigma about its weakest axis, deg, of a real problem.
double actualSigmaDeg(const HandEyeProblem& problem, const Eigen::Matrix3d& rotation, const NoiseModel& noise) {
  const ObservationIndex index = indexObservations(problem);
  const auto covariance = displacementRotationCovariance(problem, index, std::vector<char>(problem.observations.size(), 1),
                                                         rotation, noise);
  REQUIRE(covariance);
  return std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(*covariance).eigenvalues()(2)) * kDegPerRad;
}

}  // namespace

TEST_CASE("next move: after one move along X the plan asks for one across it, and predicts its sigma",
          "[calib][next_move]") {
  const SyntheticScene scene = withMoves(goodCellScene(), {{60, 0, 0}});
  const HandEyeProblem two = makeSyntheticProblem(scene, 31);
  const NoiseModel noise = sceneNoise(scene);
  const NextMovePlan plan = planNextMove(two, scene.tool_R_sensor, noise);
  INFO(plan.message);
  REQUIRE(plan.ok);
  CHECK(std::isinf(plan.rotation_sigma_deg));  // one move leaves the rotation about it open
  CHECK(plan.moves_in_one_plane);
  REQUIRE(plan.recommended >= 0);
  const MovePrediction& best = plan.candidates[static_cast<std::size_t>(plan.recommended)];
  INFO("best move " << best.move_mm.transpose() << ", sigma " << best.rotation_sigma_deg);
  CHECK(std::abs(best.move_mm.normalized().x()) < 0.75);  // across the first move, not along it
  CHECK(std::isfinite(best.rotation_sigma_deg));
  // Along X again determines nothing more.
  for (const auto& c : plan.candidates) {
    if (c.move_mm.normalized().cross(Eigen::Vector3d::UnitX()).norm() < 1e-9) CHECK(std::isinf(c.rotation_sigma_deg));
  }
  // Each prediction is the covariance of the problem that move really makes (its markers where
  // the sensor then sees them, with their noise); the diagonals are not mirror images of each
  // other about the first move, so a wrong sign of the predicted shift shows.
  int compared = 0;
  for (const auto& c : plan.candidates) {
    if (!std::isfinite(c.rotation_sigma_deg)) continue;
    const SyntheticScene three = withMoves(goodCellScene(), {{60, 0, 0}, c.move_mm});
    INFO("move " << c.move_mm.transpose());
    CHECK(c.rotation_sigma_deg == Approx(actualSigmaDeg(makeSyntheticProblem(three, 31), scene.tool_R_sensor, noise))
                                      .epsilon(0.01));
    ++compared;
  }
  CHECK(compared >= 20);
  // Longer moves across shrink the sigma: the best is the longest offered.
  CHECK(best.move_mm.norm() == Approx(80.0));
}

TEST_CASE("next move: with the moves in one plane the plan recommends a move along Z", "[calib][next_move]") {
  const SyntheticScene scene = goodCellScene();  // the reference, +X and +Y
  const HandEyeProblem problem = makeSyntheticProblem(scene, 32);
  NextMoveOptions options;
  options.target_rotation_sigma_deg = 0.001;
  const NextMovePlan plan = planNextMove(problem, scene.tool_R_sensor, sceneNoise(scene), options);
  REQUIRE(plan.ok);
  CHECK(plan.moves_in_one_plane);
  CHECK(std::isfinite(plan.rotation_sigma_deg));
  CHECK_FALSE(plan.target_reached);
  REQUIRE(plan.recommended >= 0);
  const MovePrediction& z = plan.candidates[static_cast<std::size_t>(plan.recommended)];
  CHECK(std::abs(z.move_mm.normalized().z()) == Approx(1.0));
  CHECK(z.rotation_sigma_deg < plan.rotation_sigma_deg);  // it also helps
  // Sorted: the smallest sigma first.
  for (std::size_t i = 1; i < plan.candidates.size(); ++i) {
    CHECK(plan.candidates[i].rotation_sigma_deg >= 0.99 * plan.candidates[i - 1].rotation_sigma_deg);
  }
  // Once the moves span three directions the best is recommended, and a loose target is reached.
  const SyntheticScene four = withMoves(goodCellScene(), {{60, 0, 0}, {0, 60, 0}, {0, 0, 40}});
  NextMoveOptions loose;
  loose.target_rotation_sigma_deg = 1.0;
  const NextMovePlan after = planNextMove(makeSyntheticProblem(four, 32), four.tool_R_sensor, sceneNoise(four), loose);
  REQUIRE(after.ok);
  CHECK_FALSE(after.moves_in_one_plane);
  REQUIRE(after.recommended >= 0);  // within 1 % of the best, the shortest
  const MovePrediction& pick = after.candidates[static_cast<std::size_t>(after.recommended)];
  CHECK(pick.rotation_sigma_deg <= 1.01 * after.candidates[0].rotation_sigma_deg);
  for (const auto& c : after.candidates) {
    if (c.rotation_sigma_deg <= 1.01 * after.candidates[0].rotation_sigma_deg) CHECK(pick.move_mm.norm() <= c.move_mm.norm());
  }
  CHECK(after.target_reached);
  CHECK(after.rotation_sigma_deg < plan.rotation_sigma_deg);
}

TEST_CASE("next move: moves in the XZ plane ask for a move along Y, and one line asks for none in particular",
          "[calib][next_move]") {
  const SyntheticScene xz = withMoves(goodCellScene(), {{60, 0, 0}, {0, 0, 40}});
  const NextMovePlan plan = planNextMove(makeSyntheticProblem(xz, 33), xz.tool_R_sensor, sceneNoise(xz));
  REQUIRE(plan.ok);
  REQUIRE(std::isfinite(plan.rotation_sigma_deg));
  CHECK(plan.moves_in_one_plane);
  const MovePrediction& pick = plan.candidates[static_cast<std::size_t>(plan.recommended)];
  CHECK(std::abs(pick.move_mm.normalized().y()) >= 0.5);  // out of the XZ plane
  // Captures on one line along X: the rotation is open, and the pick is one that determines it.
  const SyntheticScene line = withMoves(goodCellScene(), {{60, 0, 0}, {120, 0, 0}});
  const NextMovePlan open = planNextMove(makeSyntheticProblem(line, 34), line.tool_R_sensor, sceneNoise(line));
  REQUIRE(open.ok);
  CHECK(std::isinf(open.rotation_sigma_deg));
  CHECK(std::isfinite(open.candidates[static_cast<std::size_t>(open.recommended)].rotation_sigma_deg));
}

TEST_CASE("next move: the predicted sigma covers the error of the solve that follows the advice",
          "[calib][next_move]") {
  // 40 cells: the plan made on the first two captures (reference and +X), its recommended move
  // captured, the rotation solved from the three; its error against the truth, in units of the
  // predicted covariance (Mahalanobis, per degree of freedom), has an RMS near 1.
  double sum = 0.0;
  int n = 0;
  for (unsigned seed = 100; seed < 140; ++seed) {
    SyntheticScene scene = withMoves(goodCellScene(), {{60, 0, 0}});
    scene.robot_sigma_mm = 0.02;
    const HandEyeProblem two = makeSyntheticProblem(scene, seed);
    const NoiseModel noise = sceneNoise(scene);
    const NextMovePlan plan = planNextMove(two, scene.tool_R_sensor, noise);
    REQUIRE(plan.ok);
    const MovePrediction& next = plan.candidates[static_cast<std::size_t>(plan.recommended)];
    SyntheticScene three = withMoves(goodCellScene(), {{60, 0, 0}, next.move_mm});
    three.robot_sigma_mm = scene.robot_sigma_mm;
    const HandEyeProblem problem = makeSyntheticProblem(three, seed);
    SolveOptions options;
    options.noise = noise;
    const SolveResult r = solveHandEye(problem, options);
    INFO(r.message);
    REQUIRE(r.ok());
    // The prediction's covariance, tool frame (refinement.h), at the truth.
    HandEyeProblem predicted = two;
    predicted.robot_mm.push_back(next.robot_mm);
    const Eigen::Matrix3d sensor_R_base = (two.base_R_tool * scene.tool_R_sensor).transpose();
    for (const auto& o : two.observations) {
      if (o.capture == 0) predicted.observations.push_back({2, o.marker, o.sensor_mm - sensor_R_base * next.move_mm, o.weight});
    }
    const auto covariance = displacementRotationCovariance(
        predicted, indexObservations(predicted), std::vector<char>(predicted.observations.size(), 1), scene.tool_R_sensor,
        noise);
    REQUIRE(covariance);
    const Eigen::AngleAxisd error(r.rotation * scene.tool_R_sensor.transpose());
    const Eigen::Vector3d e = error.angle() * error.axis();
    sum += e.dot(covariance->ldlt().solve(e)) / 3.0;
    ++n;
  }
  const double rms = std::sqrt(sum / n);
  INFO("RMS Mahalanobis per dof over " << n << " cells: " << rms);
  CHECK(rms > 0.75);
  CHECK(rms < 1.33);
}
