// The rotation solvers: weighted Procrustes (minimal, over-determined, degenerate, reflection
// guard), the published two-move construction, and the robust all-pairs fit.
#include "gantrycal/calib/eye_in_hand/rotation.h"
#include "gantrycal/calib/eye_in_hand/synthetic.h"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <random>

using namespace gantrycal::calib;

namespace {

Eigen::Matrix3d randomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

Eigen::Matrix3d crossCovariance(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < a.size(); ++i) h += b[i] * a[i].transpose();
  return h;
}

}  // namespace

TEST_CASE("procrustes recovers a rotation from over-determined exact correspondences", "[calib][rotation]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d r = randomRotation(rng);
    std::vector<Eigen::Vector3d> a, b;
    for (int i = 0; i < 10; ++i) {
      a.emplace_back(u(rng), u(rng), u(rng));
      b.push_back(r * a.back());
    }
    const auto est = procrustesRotation(crossCovariance(a, b));
    REQUIRE(est.has_value());
    CHECK((*est - r).cwiseAbs().maxCoeff() < 1e-12);
  }
}

TEST_CASE("procrustes is exact from two directions (rank 2) thanks to the reflection guard", "[calib][rotation]") {
  std::mt19937 rng(8);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d r = randomRotation(rng);
    const std::vector<Eigen::Vector3d> a = {{60, 0, 0}, {0, 60, 0}, {-60, -60, 0}};
    std::vector<Eigen::Vector3d> b;
    for (const auto& x : a) b.push_back(r * x);
    const auto est = procrustesRotation(crossCovariance(a, b));
    REQUIRE(est.has_value());
    CHECK(est->determinant() == Approx(1.0));
    CHECK((*est - r).cwiseAbs().maxCoeff() < 1e-12);
  }
}

TEST_CASE("procrustes returns a proper rotation, never a reflection", "[calib][rotation]") {
  // b is a mirror image of a: the best orthogonal map is a reflection; the guard returns the best rotation.
  const std::vector<Eigen::Vector3d> a = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const std::vector<Eigen::Vector3d> b = {{1, 0, 0}, {0, 1, 0}, {0, 0, -1}};
  const auto est = procrustesRotation(crossCovariance(a, b));
  REQUIRE(est.has_value());
  CHECK(est->determinant() == Approx(1.0));
  CHECK((est->transpose() * *est - Eigen::Matrix3d::Identity()).norm() < 1e-12);
}

TEST_CASE("procrustes returns nothing from one direction or none", "[calib][rotation]") {
  const std::vector<Eigen::Vector3d> a = {{60, 0, 0}, {120, 0, 0}};
  CHECK_FALSE(procrustesRotation(crossCovariance(a, a)).has_value());
  CHECK_FALSE(procrustesRotation(Eigen::Matrix3d::Zero()).has_value());
}

TEST_CASE("the two-move construction recovers R from two orthogonal moves, not from parallel ones", "[calib][rotation][paper]") {
  std::mt19937 rng(9);
  const Eigen::Matrix3d r = randomRotation(rng);
  const Eigen::Vector3d m1(60, 0, 0), m2(0, 60, 0);
  // The board is seen to shift by -R^T m.
  const auto est = twoMoveRotation(m1, -r.transpose() * m1, m2, -r.transpose() * m2);
  REQUIRE(est.has_value());
  CHECK((*est - r).cwiseAbs().maxCoeff() < 1e-12);
  // Not orthogonal: still exact (R U V^-1).
  const Eigen::Vector3d m3(40, 40, 5);
  const auto skewed = twoMoveRotation(m1, -r.transpose() * m1, m3, -r.transpose() * m3);
  REQUIRE(skewed.has_value());
  CHECK((*skewed - r).cwiseAbs().maxCoeff() < 1e-12);
  CHECK_FALSE(twoMoveRotation(m1, -r.transpose() * m1, 2 * m1, -2 * r.transpose() * m1).has_value());
  CHECK_FALSE(twoMoveRotation(m1, Eigen::Vector3d::Zero(), m2, m2).has_value());
}

TEST_CASE("the all-pairs cost equals the centred one: fitRotation is Procrustes over every pair", "[calib][rotation]") {
  // Build H explicitly from every pair (a, b) of every marker with weight w_a w_b / W (eq. (3)).
  SyntheticScene scene = goodCellScene(5, 60.0);
  HandEyeProblem problem = makeSyntheticProblem(scene, 21);
  std::mt19937 rng(22);
  std::uniform_real_distribution<double> w(0.5, 2.0);
  for (auto& o : problem.observations) o.weight = w(rng);
  // Some markers missing in some captures.
  problem.observations.erase(std::remove_if(problem.observations.begin(), problem.observations.end(),
                                            [](const MarkerObservation& o) { return (o.marker + o.capture) % 7 == 0; }),
                             problem.observations.end());
  const ObservationIndex index = indexObservations(problem);
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (const MarkerTrack& t : index.tracks) {
    double total = 0.0;
    for (int i = t.begin; i < t.end; ++i) total += problem.observations[index.order[i]].weight;
    for (int i = t.begin; i < t.end; ++i) {
      for (int j = i + 1; j < t.end; ++j) {
        const auto& oa = problem.observations[index.order[i]];
        const auto& ob = problem.observations[index.order[j]];
        const Eigen::Vector3d d = ob.sensor_mm - oa.sensor_mm;                      // sensor shift
        const Eigen::Vector3d m = -(problem.robot_mm[ob.capture] - problem.robot_mm[oa.capture]);  // (2)
        h += oa.weight * ob.weight / total * m * d.transpose();
      }
    }
  }
  const auto pairs = procrustesRotation(h);
  RotationFitOptions plain;
  plain.loss = RobustLoss::none;
  const auto fit = fitRotation(problem, index, plain);
  REQUIRE(pairs.has_value());
  REQUIRE(fit.has_value());
  CHECK((fit->tool_R_sensor - *pairs).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(rotationErrorDeg(fit->tool_R_sensor, scene.tool_R_sensor) < 0.05);
}

TEST_CASE("the robust fit names outlier markers, and a capture whose markers mostly disagree", "[calib][rotation][robust]") {
  const SyntheticScene scene = goodCellScene(5, 60.0);
  HandEyeProblem problem = makeSyntheticProblem(scene, 31);
  std::mt19937 rng(32);
  std::normal_distribution<double> n(0.0, 1.0);
  // Capture 3: 40 of its 63 markers misplaced by ~1 mm (a bad cloud); capture 1: marker 5 by 3 mm.
  for (auto& o : problem.observations) {
    if (o.capture == 3 && o.marker < 40) o.sensor_mm += Eigen::Vector3d(n(rng), n(rng), n(rng));
    if (o.capture == 1 && o.marker == 5) o.sensor_mm.z() += 3.0;
  }
  const ObservationIndex index = indexObservations(problem);
  RotationFitOptions options;
  options.min_scale_mm = 0.005;
  const auto fit = fitRotation(problem, index, options);
  REQUIRE(fit.has_value());
  CHECK(fit->outlier_captures == std::vector<int>{3});
  int in_capture_3 = 0;
  bool marker_5 = false;
  for (const auto& o : fit->outliers) {
    in_capture_3 += o.capture == 3 ? 1 : 0;
    marker_5 |= o.capture == 1 && o.marker == 5;
    CHECK((o.capture == 3 || o.marker == 5));
  }
  CHECK(in_capture_3 >= 32);
  CHECK(marker_5);
  CHECK(rotationErrorDeg(fit->tool_R_sensor, scene.tool_R_sensor) < 0.05);
  for (const auto& o : fit->outliers) CHECK(fit->robust_weights[o.observation] < 0.5);
}
