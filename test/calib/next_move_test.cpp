// The next move to capture (calib/eye_in_hand/next_move.h): the plan's predictions against the
// problems the moves would really make, and against the errors of the solves that follow them.
#include "gantrycal/calib/eye_in_hand/next_move.h"
#include "gantrycal/calib/angles.h"
#include "gantrycal/calib/common/geometry.h"
#include "gantrycal/calib/eye_in_hand/displacement_noise.h"
#include "gantrycal/calib/eye_in_hand/hand_eye.h"
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/eye_in_hand/refinement.h"
#include "gantrycal/calib/eye_in_hand/rotation.h"
#include "gantrycal/calib/eye_in_hand/synthetic.h"

#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <sstream>
#include <string>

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
  REQUIRE(after.recommended >= 0);  // of those with 95 % of the best gain, the shortest
  const MovePrediction& pick = after.candidates[static_cast<std::size_t>(after.recommended)];
  const auto gain = [&](const MovePrediction& c) {
    return after.rotation_sigma_deg * after.rotation_sigma_deg - c.rotation_sigma_deg * c.rotation_sigma_deg;
  };
  CHECK(gain(pick) >= 0.95 * gain(after.candidates[0]));
  for (const auto& c : after.candidates) {
    if (gain(c) >= 0.95 * gain(after.candidates[0])) CHECK(pick.move_mm.norm() <= c.move_mm.norm());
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

TEST_CASE("next move: what the rotation's uncertainty puts on a point", "[calib][next_move]") {
  // Isotropic: sigma |q| per axis across q, sqrt(2) sigma |q| in length, whatever the direction of q.
  const Eigen::Matrix3d iso = Eigen::Matrix3d::Identity() * 1e-8;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  CHECK(workingPointSigmaMm(iso, r, Eigen::Vector3d(0, 0, 400)) == Approx(std::sqrt(2.0) * 1e-4 * 400).epsilon(1e-9));
  // Monte Carlo: the RMS length of dtheta x q over draws of dtheta.
  {
    Eigen::Matrix3d c;
    c << 4e-8, 1e-8, 0, 1e-8, 2e-8, -5e-9, 0, -5e-9, 1e-8;
    const Eigen::Matrix3d l = c.llt().matrixL();
    std::mt19937 rng(5);
    std::normal_distribution<double> g;
    const Eigen::Vector3d p(30, -40, 400);
    double sum = 0.0;
    const int draws = 20000;
    for (int i = 0; i < draws; ++i) {
      const Eigen::Vector3d theta = l * Eigen::Vector3d(g(rng), g(rng), g(rng));
      sum += theta.cross(r * p).squaredNorm();
    }
    CHECK(workingPointSigmaMm(c, r, p) == Approx(std::sqrt(sum / draws)).epsilon(0.02));
  }
  // A rotation error only about the point's own direction moves it nowhere.
  const Eigen::Vector3d q = r * Eigen::Vector3d(30, -40, 400);
  const Eigen::Matrix3d about = q.normalized() * q.normalized().transpose() * 1e-6;
  CHECK(workingPointSigmaMm(about, r, Eigen::Vector3d(30, -40, 400)) == Approx(0.0).margin(1e-9));
  CHECK(std::isinf(workingPointSigmaMm(Eigen::Matrix3d::Identity() * INFINITY, r, Eigen::Vector3d(0, 0, 1))));
  // The plan's numbers are its covariances' at the working point asked for.
  const SyntheticScene scene = goodCellScene();
  const HandEyeProblem problem = makeSyntheticProblem(scene, 33);
  NextMoveOptions options;
  options.working_points_sensor_mm = {{0, 0, 400}, {60, -45, 400}};
  const NextMovePlan plan = planNextMove(problem, scene.tool_R_sensor, sceneNoise(scene), options);
  REQUIRE(plan.ok);
  const auto worst = [&](const Eigen::Matrix3d& covariance) {  // the RMS over the two
    return std::sqrt((std::pow(workingPointSigmaMm(covariance, scene.tool_R_sensor, options.working_points_sensor_mm[0]), 2) +
                      std::pow(workingPointSigmaMm(covariance, scene.tool_R_sensor, options.working_points_sensor_mm[1]), 2)) /
                     2.0);
  };
  CHECK(plan.working_point_sigma_mm == Approx(worst(plan.rotation_covariance)));
  for (std::size_t i = 0; i < plan.candidates.size(); ++i) {
    const MovePrediction& c = plan.candidates[i];
    CHECK(c.working_point_sigma_mm == Approx(worst(c.rotation_covariance)));
    CHECK(c.working_point_sigma_mm <= plan.working_point_sigma_mm * 1.0001);  // a capture more never hurts
    // Ranked by what they leave on the working points.
    if (i > 0) CHECK(c.working_point_sigma_mm >= plan.candidates[i - 1].working_point_sigma_mm);
  }
}

namespace {

/// The first capture's markers, sensor frame: the board where the work is.
std::vector<Eigen::Vector3d> firstCaptureMarkers(const HandEyeProblem& problem) {
  std::vector<Eigen::Vector3d> points;
  for (const auto& o : problem.observations) {
    if (o.capture == 0) points.push_back(o.sensor_mm);
  }
  return points;
}

/// The RMS error the rotation's uncertainty puts on the first capture's markers, mm, of a real
/// problem (its covariance at the truth, with the noise it was drawn with).
double shareOnBoard(const HandEyeProblem& problem, const SyntheticScene& scene, const NoiseModel& noise) {
  const ObservationIndex index = indexObservations(problem);
  const auto covariance = displacementRotationCovariance(
      problem, index, std::vector<char>(problem.observations.size(), 1), scene.tool_R_sensor, noise);
  if (!covariance) return INFINITY;
  const std::vector<Eigen::Vector3d> points = firstCaptureMarkers(problem);
  double sum = 0.0;
  for (const auto& p : points) sum += std::pow(workingPointSigmaMm(*covariance, scene.tool_R_sensor, p), 2);
  return std::sqrt(sum / static_cast<double>(points.size()));
}

/// The captures needed to bring the share to `target_mm`: the first count whose share meets it
/// (shares[k] is the share with k + 2 captures); kMaxCaptures + 1 when none does.
int capturesFor(const std::vector<double>& shares, double target_mm);

constexpr int kMaxCaptures = 15;

/// The fixed patterns' value after each capture, their moves repeated up to kMaxCaptures captures:
/// `xy`'s into out[1], `six`'s into out[2].
template <typename Value>
void fixedPatterns(const std::vector<Eigen::Vector3d>& xy, const std::vector<Eigen::Vector3d>& six, Value value,
                   std::vector<std::vector<double>>& out) {
  for (const auto* pattern : {&xy, &six}) {
    std::vector<Eigen::Vector3d> moves;
    auto& series = out[pattern == &xy ? 1 : 2];
    while (static_cast<int>(moves.size()) + 1 < kMaxCaptures) {
      moves.push_back((*pattern)[moves.size() % pattern->size()]);
      series.push_back(value(moves));
    }
  }
}

int capturesFor(const std::vector<double>& shares, double target_mm) {
  for (std::size_t k = 0; k < shares.size(); ++k) {
    if (shares[k] <= target_mm) return static_cast<int>(k) + 2;
  }
  return kMaxCaptures + 1;
}

}  // namespace

TEST_CASE("next move: following the advice reaches a target with fewer captures than fixed patterns",
          "[calib][next_move]") {
  // docs/accuracy.md, "The capture assistant": 20 cells as in the coverage test (robot noise
  // 0.02 mm). Each policy adds captures (up to 15); after each, the RMS error the rotation's
  // uncertainty puts on the board's markers, from the covariance of the real problem. The
  // captures each policy needs for the targets 0.14, 0.12 and 0.10 mm are compared. The advice:
  // the first move the longest across (80 mm along X, as the assistant says), then the plan's
  // pick (lengths 20-80 mm across, 20 and 40 along Z, the working points the first capture's
  // markers), made with the rotation solved from the captures so far (the truth for the second
  // move only, when one move leaves it open). The fixed x, y pattern: +X, +Y, the reference again,
  // repeated; the fixed 6-stop pattern: +X, +Y, -Z, -X, -Y, the reference, repeated; their moves
  // 80 mm across and 40 along Z, the longest the advice has.
  const std::vector<double> targets{0.14, 0.12, 0.10};
  const std::vector<Eigen::Vector3d> xy{{80, 0, 0}, {0, 80, 0}, {0, 0, 0}};
  const std::vector<Eigen::Vector3d> six{{80, 0, 0}, {0, 80, 0}, {0, 0, -40}, {-80, 0, 0}, {0, -80, 0}, {0, 0, 0}};
  // [policy][target]: the captures needed, summed over the cells, and the worst.
  std::vector<std::vector<int>> total(3, std::vector<int>(targets.size(), 0)), worst = total;
  double mahalanobis = 0.0;
  int cells = 0;
  for (unsigned seed = 200; seed < 220; ++seed) {
    SyntheticScene base = goodCellScene();
    base.robot_sigma_mm = 0.02;
    const NoiseModel noise = sceneNoise(base);
    auto sceneOf = [&](const std::vector<Eigen::Vector3d>& moves) {
      SyntheticScene s = withMoves(base, moves);
      s.robot_sigma_mm = base.robot_sigma_mm;
      return s;
    };
    auto share = [&](const std::vector<Eigen::Vector3d>& moves) {
      const SyntheticScene s = sceneOf(moves);
      return shareOnBoard(makeSyntheticProblem(s, seed), s, noise);
    };
    std::vector<std::vector<double>> shares(3);
    fixedPatterns(xy, six, share, shares);
    // The advice.
    std::vector<Eigen::Vector3d> moves{{80, 0, 0}};
    shares[0].push_back(share(moves));
    Eigen::Matrix3d predicted = Eigen::Matrix3d::Zero();
    while (static_cast<int>(moves.size()) + 1 < kMaxCaptures && shares[0].back() > targets.back()) {
      const SyntheticScene s = sceneOf(moves);
      const HandEyeProblem problem = makeSyntheticProblem(s, seed);
      Eigen::Matrix3d rotation = s.tool_R_sensor;
      if (moves.size() >= 2) {
        const auto fit = fitRotation(problem, indexObservations(problem));
        REQUIRE(fit);
        rotation = fit->tool_R_sensor;
      }
      NextMoveOptions options;
      options.working_points_sensor_mm = firstCaptureMarkers(problem);
      const NextMovePlan plan = planNextMove(problem, rotation, noise, options);
      REQUIRE(plan.ok);
      const MovePrediction& pick = plan.candidates[static_cast<std::size_t>(plan.recommended)];
      moves.push_back(pick.move_mm);
      predicted = pick.rotation_covariance;
      shares[0].push_back(share(moves));
    }
    for (std::size_t p = 0; p < 3; ++p) {
      for (std::size_t t = 0; t < targets.size(); ++t) {
        const int n = capturesFor(shares[p], targets[t]);
        total[p][t] += n;
        worst[p][t] = std::max(worst[p][t], n);
      }
    }
    // The prediction of the last move against the solve that followed it.
    const SyntheticScene s = sceneOf(moves);
    SolveOptions options;
    options.noise = noise;
    const SolveResult r = solveHandEye(makeSyntheticProblem(s, seed), options);
    INFO(r.message);
    REQUIRE(r.ok());
    REQUIRE(predicted.allFinite());
    const Eigen::AngleAxisd error(r.rotation * s.tool_R_sensor.transpose());
    const Eigen::Vector3d e = error.angle() * error.axis();
    mahalanobis += e.dot(predicted.ldlt().solve(e)) / 3.0;
    ++cells;
  }
  const double rms = std::sqrt(mahalanobis / cells);
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(2);
  out << "captures to reach the target (mean over " << cells << " cells, worst; " << kMaxCaptures + 1 << " = not within "
      << kMaxCaptures << ")\n  target mm      ";
  for (const double t : targets) out << "  " << t << "       ";
  const char* names[] = {"advice      ", "fixed x, y  ", "fixed 6-stop"};
  for (std::size_t p = 0; p < 3; ++p) {
    out << "\n  " << names[p] << "  ";
    for (std::size_t t = 0; t < targets.size(); ++t) {
      out << "  " << static_cast<double>(total[p][t]) / cells << " (" << worst[p][t] << ")";
    }
  }
  out << "\nthe advice's last prediction vs the solve's rotation error: RMS Mahalanobis per dof " << rms;
  const std::string table = out.str();
  INFO(table);
  if (std::getenv("GANTRYCAL_PRINT_FIGURES")) std::printf("%s\n", table.c_str());
  int advice_sum = 0, six_sum = 0;
  for (std::size_t t = 0; t < targets.size(); ++t) {
    INFO("target " << targets[t] << " mm");
    CHECK(total[0][t] < total[1][t]);   // fewer than the x, y pattern at every target
    CHECK(total[0][t] <= total[2][t]);  // never more than the 6-stop pattern,
    CHECK(worst[0][t] <= kMaxCaptures);
    advice_sum += total[0][t];
    six_sum += total[2][t];
  }
  CHECK(advice_sum < six_sum);  // and fewer over the targets
  // The table of docs/accuracy.md ("The capture assistant"): every draw needs the same count.
  const int documented[3][3] = {{5, 5, 6}, {7, 9, 13}, {5, 6, 6}};
  for (std::size_t p = 0; p < 3; ++p) {
    for (std::size_t t = 0; t < targets.size(); ++t) {
      INFO("policy " << names[p] << ", target " << targets[t] << " mm: update docs/accuracy.md with the test");
      CHECK(total[p][t] == documented[p][t] * cells);
      CHECK(worst[p][t] == documented[p][t]);
    }
  }
  CHECK(rms > 0.75);
  CHECK(rms < 1.33);
}

namespace {

/// The markers the assistant advises as contacts: the `count` of the first capture farthest apart.
std::vector<int> plannedContacts(const HandEyeProblem& problem, std::size_t count) {
  std::vector<int> ids;
  std::vector<Eigen::Vector3d> points;
  for (const auto& o : problem.observations) {
    if (o.capture == 0) {
      ids.push_back(o.marker);
      points.push_back(o.sensor_mm);
    }
  }
  std::vector<int> out;
  for (const std::size_t i : farthestPointOrder(points, count)) out.push_back(ids[i]);
  return out;
}

/// The whole calibration's 1-sigma error on the first capture's markers (RMS over them of
/// sqrt(trace(J C J^T)), J = [-B [R p]x, B]) of a real problem with its contacts, its covariance
/// at the truth with the noise it was drawn with.
double wholeOnBoard(const HandEyeProblem& problem, const SyntheticScene& scene, const NoiseModel& noise) {
  const ObservationIndex index = indexObservations(problem);
  const std::vector<char> use(problem.observations.size(), 1);
  std::vector<int> contacts(problem.contacts.size());
  for (std::size_t c = 0; c < contacts.size(); ++c) contacts[c] = static_cast<int>(c);
  RefineOptions refine;
  refine.loss = RobustLoss::none;
  const RefinementInput input{problem, index, use, contacts, scene.tool_R_sensor, scene.tool_t_sensor_mm, noise, refine};
  const auto covariance = handEyeCovariance(input);
  if (!covariance || !covariance->allFinite()) return INFINITY;
  double sum = 0.0;
  const std::vector<Eigen::Vector3d> points = firstCaptureMarkers(problem);
  for (const auto& p : points) {
    const Eigen::Vector3d q = scene.tool_R_sensor * p;
    Eigen::Matrix3d cross;
    cross << 0, -q.z(), q.y(), q.z(), 0, -q.x(), -q.y(), q.x(), 0;
    Eigen::Matrix<double, 3, 6> j;
    j.leftCols<3>() = -problem.base_R_tool * cross;
    j.rightCols<3>() = problem.base_R_tool;
    sum += (j * *covariance * j.transpose()).trace();
  }
  return std::sqrt(sum / static_cast<double>(points.size()));
}

}  // namespace

TEST_CASE("next move: with the contacts planned the whole error on the board is the solve's own covariance's",
          "[calib][next_move]") {
  // The plan's whole error for each candidate against the covariance of the problem that move
  // really makes (exact markers, so that its new capture sees what the plan assumed), with the
  // planned contacts touched.
  SyntheticScene scene = goodCellScene();
  const HandEyeProblem three = makeSyntheticProblem(scene, 41, true);
  const std::vector<int> planned = plannedContacts(three, 2);
  REQUIRE(planned.size() == 2);
  const NoiseModel noise = sceneNoise(scene);
  NextMoveOptions options;
  options.working_points_sensor_mm = firstCaptureMarkers(three);
  options.planned_contact_markers = planned;
  const NextMovePlan plan = planNextMove(three, scene.tool_R_sensor, noise, options);
  REQUIRE(plan.ok);
  CHECK(plan.includes_touches);
  CHECK(plan.touch_floor_mm == Approx(std::sqrt(1.5) * noise.contact_sigma_mm));
  scene.contact_markers = planned;
  scene.check_markers.clear();
  {
    const HandEyeProblem now = makeSyntheticProblem(scene, 41, true);
    CHECK(plan.working_point_sigma_mm == Approx(wholeOnBoard(now, scene, noise)).epsilon(1e-6));
  }
  // The rotation's share alone, without the contacts planned, is larger: its lever arm is from the
  // sensor, while t fitted to the contacts takes most of it back on the board.
  NextMoveOptions alone = options;
  alone.planned_contact_markers.clear();
  const NextMovePlan share = planNextMove(three, scene.tool_R_sensor, noise, alone);
  CHECK_FALSE(share.includes_touches);
  CHECK(share.touch_floor_mm == 0.0);
  for (std::size_t i = 0; i < plan.candidates.size(); i += 5) {
    const MovePrediction& c = plan.candidates[i];
    INFO("candidate " << c.move_mm.transpose());
    SyntheticScene with = scene;
    with.robot_mm.push_back(c.robot_mm);
    const HandEyeProblem real = makeSyntheticProblem(with, 41, true);
    CHECK(c.working_point_sigma_mm == Approx(wholeOnBoard(real, with, noise)).epsilon(1e-3));
    CHECK(c.working_point_sigma_mm >= plan.touch_floor_mm * 0.9);
  }
  // Ranked by the whole error.
  for (std::size_t i = 1; i < plan.candidates.size(); ++i) {
    CHECK(plan.candidates[i].working_point_sigma_mm >= plan.candidates[i - 1].working_point_sigma_mm);
  }
  // One move: the rotation, and so the whole error, is not determined yet.
  SyntheticScene one = withMoves(goodCellScene(), {{60, 0, 0}});
  const HandEyeProblem two = makeSyntheticProblem(one, 41);
  options.working_points_sensor_mm = firstCaptureMarkers(two);
  const NextMovePlan open = planNextMove(two, one.tool_R_sensor, noise, options);
  REQUIRE(open.ok);
  CHECK(std::isinf(open.working_point_sigma_mm));
  CHECK(std::isfinite(open.candidates[static_cast<std::size_t>(open.recommended)].working_point_sigma_mm));
}

TEST_CASE("next move: the whole error predicted on the board covers the calibration's, and the advice reaches it "
          "with fewer captures",
          "[calib][next_move]") {
  // docs/accuracy.md, "The capture assistant": 30 cells (robot noise 0.02 mm, twice the prior),
  // worked as the assistant works them: the contacts planned are the two markers of the first
  // capture farthest apart, the noise the priors (NoiseModel's defaults) until three captures
  // measure it (measureDisplacementNoise), the rotation the truth for the second move only and
  // fitted after that. The advice follows the plan until the whole error on the board (at the
  // truth, from the covariance of the real problem with its contacts) meets the lowest target or
  // 15 captures; then the planned markers are touched (contact noise 0.03 mm) and the problem
  // solved (solveHandEye, the priors). Coverage: the error that solve's transform puts on the first
  // capture's markers (RMS over them) over the last plan's prediction for it, RMS over the cells.
  // Captures needed: as in the test above, for the whole error; the fixed patterns' moves the same.
  // Targets just above the touches' own floor (sqrt(3 / 2) x 0.03 = 0.037 mm): most of the error
  // is theirs, and every capture takes a little of the rotation's rest.
  const std::vector<double> targets{0.045, 0.042, 0.040, 0.039};
  const std::vector<Eigen::Vector3d> xy{{80, 0, 0}, {0, 80, 0}, {0, 0, 0}};
  const std::vector<Eigen::Vector3d> six{{80, 0, 0}, {0, 80, 0}, {0, 0, -40}, {-80, 0, 0}, {0, -80, 0}, {0, 0, 0}};
  std::vector<std::vector<int>> total(3, std::vector<int>(targets.size(), 0)), worst = total;
  double ratio_sq = 0.0;
  int cells = 0;
  const NoiseModel prior;  // what a user states: robot 0.01 mm, half the truth
  for (unsigned seed = 300; seed < 330; ++seed) {
    SyntheticScene base = goodCellScene();
    base.robot_sigma_mm = 0.02;
    base.check_markers.clear();
    base.contact_markers = plannedContacts(makeSyntheticProblem(base, seed), 2);
    REQUIRE(base.contact_markers.size() == 2);
    const NoiseModel truth = sceneNoise(base);
    auto sceneOf = [&](const std::vector<Eigen::Vector3d>& moves) {
      SyntheticScene s = withMoves(base, moves);
      s.robot_sigma_mm = base.robot_sigma_mm;
      s.contact_markers = base.contact_markers;
      s.check_markers.clear();
      return s;
    };
    auto whole = [&](const std::vector<Eigen::Vector3d>& moves) {
      const SyntheticScene s = sceneOf(moves);
      return wholeOnBoard(makeSyntheticProblem(s, seed), s, truth);
    };
    std::vector<std::vector<double>> errors(3);
    fixedPatterns(xy, six, whole, errors);
    std::vector<Eigen::Vector3d> moves{{80, 0, 0}};
    errors[0].push_back(whole(moves));
    double predicted = INFINITY;
    while (static_cast<int>(moves.size()) + 1 < kMaxCaptures && errors[0].back() > targets.back()) {
      const SyntheticScene s = sceneOf(moves);
      const HandEyeProblem problem = makeSyntheticProblem(s, seed);
      Eigen::Matrix3d rotation = s.tool_R_sensor;
      NoiseModel noise = prior;
      if (moves.size() >= 2) {
        const ObservationIndex index = indexObservations(problem);
        const auto fit = fitRotation(problem, index);
        REQUIRE(fit);
        rotation = fit->tool_R_sensor;
        const NoiseReport measured =
            measureDisplacementNoise(problem, index, rotation, std::vector<char>(problem.observations.size(), 1), prior);
        noise.sensor_sigma_mm = measured.sensor.used_mm;
        noise.robot_sigma_mm = measured.robot.used_mm;
      }
      NextMoveOptions options;
      options.working_points_sensor_mm = firstCaptureMarkers(problem);
      options.planned_contact_markers = base.contact_markers;
      const NextMovePlan plan = planNextMove(problem, rotation, noise, options);
      REQUIRE(plan.ok);
      const MovePrediction& pick = plan.candidates[static_cast<std::size_t>(plan.recommended)];
      moves.push_back(pick.move_mm);
      predicted = pick.working_point_sigma_mm;
      errors[0].push_back(whole(moves));
    }
    for (std::size_t p = 0; p < 3; ++p) {
      for (std::size_t t = 0; t < targets.size(); ++t) {
        const int n = capturesFor(errors[p], targets[t]);
        total[p][t] += n;
        worst[p][t] = std::max(worst[p][t], n);
      }
    }
    // The solve after the touches, against the last prediction.
    const SyntheticScene s = sceneOf(moves);
    const HandEyeProblem problem = makeSyntheticProblem(s, seed);
    SolveOptions options;
    options.noise = prior;
    const SolveResult r = solveHandEye(problem, options);
    INFO(r.message);
    REQUIRE(r.ok());
    REQUIRE(std::isfinite(predicted));
    double sum = 0.0;
    const std::vector<Eigen::Vector3d> points = firstCaptureMarkers(problem);
    for (const auto& p : points) {
      const Eigen::Vector3d e = (r.rotation * p + r.translation_mm) - (s.tool_R_sensor * p + s.tool_t_sensor_mm);
      sum += e.squaredNorm();
    }
    ratio_sq += sum / static_cast<double>(points.size()) / (predicted * predicted);
    ++cells;
  }
  const double rms = std::sqrt(ratio_sq / cells);
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(2);
  out << "captures to reach the whole error on the board (mean over " << cells << " cells, worst; " << kMaxCaptures + 1
      << " = not within " << kMaxCaptures << ")\n  target mm      ";
  out.precision(3);
  for (const double t : targets) out << "  " << t << "      ";
  out.precision(2);
  const char* names[] = {"advice      ", "fixed x, y  ", "fixed 6-stop"};
  for (std::size_t p = 0; p < 3; ++p) {
    out << "\n  " << names[p] << "  ";
    for (std::size_t t = 0; t < targets.size(); ++t) {
      out << "  " << static_cast<double>(total[p][t]) / cells << " (" << worst[p][t] << ")";
    }
  }
  out << "\nthe solve's error on the board over the last prediction (noise measured as the assistant does): RMS "
      << rms;
  const std::string table = out.str();
  INFO(table);
  if (std::getenv("GANTRYCAL_PRINT_FIGURES")) std::printf("%s\n", table.c_str());
  for (std::size_t t = 0; t < targets.size(); ++t) {
    INFO("target " << targets[t] << " mm");
    CHECK(total[0][t] < total[1][t]);   // fewer than the x, y pattern at every target,
    CHECK(total[0][t] <= total[2][t]);  // never more than the 6-stop pattern (here: as many)
    CHECK(worst[0][t] <= kMaxCaptures);
  }
  // The table of docs/accuracy.md ("The whole error on the board"): every draw needs the same count.
  const int documented[3][4] = {{5, 6, 9, 12}, {6, 9, 15, 16}, {5, 6, 9, 12}};
  for (std::size_t p = 0; p < 3; ++p) {
    for (std::size_t t = 0; t < targets.size(); ++t) {
      INFO("policy " << names[p] << ", target " << targets[t] << " mm: update docs/accuracy.md with the test");
      CHECK(total[p][t] == documented[p][t] * cells);
      CHECK(worst[p][t] == documented[p][t]);
    }
  }
  CHECK(rms > 0.75);
  CHECK(rms < 1.33);
}
