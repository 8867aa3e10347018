// solveHandEye end to end on synthetic cells: exactness, tables, outliers, the published method.
#include "gantrycal/calib/eye_in_hand/hand_eye.h"
#include "gantrycal/calib/eye_in_hand/synthetic.h"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <algorithm>

using namespace gantrycal::calib;

namespace {

SyntheticScene noiseFree(SyntheticScene scene) {
  scene.sensor_sigma_mm = scene.robot_sigma_mm = scene.contact_sigma_mm = 0.0;
  return scene;
}

}  // namespace

TEST_CASE("noise-free captures give R and t exact to 1e-9", "[calib][hand_eye]") {
  const SyntheticScene scene = noiseFree(goodCellScene());
  const HandEyeProblem problem = makeSyntheticProblem(scene, 1);
  for (const bool refine : {false, true}) {
    SolveOptions options;
    options.refine = refine;
    const SolveResult r = solveHandEye(problem, options);
    INFO("refine " << refine << ": " << r.message);
    REQUIRE(r.ok());
    CHECK(r.refined == refine);
    CHECK((r.rotation - scene.tool_R_sensor).cwiseAbs().maxCoeff() < 1e-9);
    CHECK((r.translation_mm - scene.tool_t_sensor_mm).cwiseAbs().maxCoeff() < 1e-9);
    CHECK(r.check_max_mm < 1e-9);
    CHECK(r.translation_redundant);
    CHECK_FALSE(r.best_effort);
    CHECK(r.outlier_markers.empty());
    CHECK(r.outlier_contacts.empty());
  }
}

TEST_CASE("noise-free captures are exact with a rotated tool and more captures", "[calib][hand_eye]") {
  SyntheticScene scene = noiseFree(goodCellScene(6, 80.0, 5));
  scene.base_R_tool = Eigen::AngleAxisd(0.5 * 3.14159265358979, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const SolveResult r = solveHandEye(makeSyntheticProblem(scene, 2));
  INFO(r.message);
  REQUIRE(r.ok());
  CHECK((r.rotation - scene.tool_R_sensor).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((r.translation_mm - scene.tool_t_sensor_mm).cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("the published method is exact on noise-free data from its two orthogonal moves", "[calib][hand_eye][paper]") {
  const SyntheticScene scene = noiseFree(goodCellScene());
  SolveOptions options;
  options.method = Method::paper;
  const SolveResult r = solveHandEye(makeSyntheticProblem(scene, 3), options);
  INFO(r.message);
  REQUIRE(r.ok());
  CHECK(r.method == Method::paper);
  CHECK_FALSE(r.refined);
  CHECK_FALSE(r.uncertainty.has_value());
  CHECK((r.rotation - scene.tool_R_sensor).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((r.translation_mm - scene.tool_t_sensor_mm).cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("the result carries residual tables per pair, per marker, per contact and per check", "[calib][hand_eye]") {
  const SyntheticScene scene = goodCellScene();
  const HandEyeProblem problem = makeSyntheticProblem(scene, 4);
  const SolveResult r = solveHandEye(problem);
  INFO(r.message);
  REQUIRE(r.ok());
  // 3 captures: pairs (0,1), (0,2), (1,2), each with all 63 markers.
  REQUIRE(r.displacement.pairs.size() == 3);
  for (const PairResidual& p : r.displacement.pairs) {
    CHECK(p.markers == 63);
    CHECK(p.rms_mm > 0.0);
    CHECK(p.rms_mm < 0.1);
    CHECK(p.max_mm >= p.rms_mm);
  }
  CHECK(r.displacement.markers.size() == 63);
  // Contacts: one row each, all inliers, residuals at the contact noise.
  REQUIRE(r.contacts.size() == problem.contacts.size());
  for (const ContactResult& c : r.contacts) {
    CHECK(c.inlier);
    CHECK(c.captures == 3);
    CHECK(c.residual_norm_mm < 0.2);
    CHECK(c.agrees_with == 3);
  }
  // Checks: predicted vs measured, mean and max consistent with the rows.
  REQUIRE(r.checks.size() == 16);
  double sum = 0.0, max = 0.0;
  for (const CheckResult& c : r.checks) {
    CHECK(c.captures == 3);
    CHECK((c.error_mm - (c.predicted_mm - c.measured_mm)).norm() < 1e-12);
    CHECK(c.error_norm_mm == Approx(c.error_mm.norm()));
    CHECK(c.expected_error_mm > 0.0);
    sum += c.error_norm_mm;
    max = std::max(max, c.error_norm_mm);
  }
  CHECK(r.check_mean_mm == Approx(sum / 16));
  CHECK(r.check_max_mm == Approx(max));
  // Uncertainty from the covariance: positive, small for this cell.
  REQUIRE(r.uncertainty.has_value());
  CHECK(r.uncertainty->rotation_deg > 0.0);
  CHECK(r.uncertainty->rotation_deg < 0.05);
  CHECK(r.uncertainty->translation_mm.minCoeff() > 0.0);
  CHECK(r.uncertainty->translation_mm.maxCoeff() < 0.2);
  CHECK(r.robot_correction_mm.size() == 3);
  CHECK(r.motion.ok);
  CHECK(r.motion.rank == 2);
  CHECK(r.units.verdict == UnitsVerdict::consistent);
}

TEST_CASE("outlier markers are named with their captures and do not move the result", "[calib][hand_eye][robust]") {
  const SyntheticScene scene = goodCellScene();
  const HandEyeProblem clean = makeSyntheticProblem(scene, 5);
  HandEyeProblem bad = clean;
  // Markers 10 and 40 misplaced by 2 mm and 1 mm in capture 1, marker 22 by 1.5 mm in capture 2.
  for (MarkerObservation& o : bad.observations) {
    if (o.capture == 1 && o.marker == 10) o.sensor_mm += Eigen::Vector3d(2.0, 0.0, 0.0);
    if (o.capture == 1 && o.marker == 40) o.sensor_mm += Eigen::Vector3d(0.0, 0.0, 1.0);
    if (o.capture == 2 && o.marker == 22) o.sensor_mm += Eigen::Vector3d(0.9, -1.2, 0.0);
  }
  for (const RobustLoss loss : {RobustLoss::huber, RobustLoss::tukey}) {
    SolveOptions options;
    options.loss = loss;
    const SolveResult reference = solveHandEye(clean, options);
    REQUIRE(reference.ok());
    const SolveResult r = solveHandEye(bad, options);
    INFO(robustLossName(loss) << ": " << r.message);
    REQUIRE(r.ok());
    CHECK(r.outlier_markers == std::vector<int>{10, 22, 40});
    REQUIRE(r.outlier_observations.size() == 3);
    for (const ObservationOutlier& o : r.outlier_observations) {
      CHECK(o.capture == (o.marker == 22 ? 2 : 1));
      CHECK(o.residual_sigma > options.outlier_threshold_sigma);
    }
    CHECK(r.outlier_captures.empty());
    CHECK(rotationErrorDeg(r.rotation, reference.rotation) < 2e-3);
    CHECK((r.translation_mm - reference.translation_mm).norm() < 0.01);
  }
  // Without the robust loss they are still named, but the rotation moves.
  SolveOptions plain;
  plain.loss = RobustLoss::none;
  const SolveResult r = solveHandEye(bad, plain);
  CHECK(r.outlier_markers == std::vector<int>{10, 22, 40});
}

TEST_CASE("tool_T_sensor maps sensor points into the tool frame", "[calib][hand_eye]") {
  SolveResult r;
  r.rotation = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  r.translation_mm = Eigen::Vector3d(1, 2, 3);
  const Eigen::Vector3d p(10, 20, 30);
  CHECK((r.transform() * p - (r.rotation * p + r.translation_mm)).norm() < 1e-12);
  CHECK(std::string(statusName(Status::no_contact_consensus)) == "no_contact_consensus");
  CHECK(std::string(methodName(Method::paper)) == "paper");
}

TEST_CASE("a contact carrying a correction's covariance (a C axis's offset) weighs by it and is not called an "
          "outlier for it",
          "[calib][hand_eye][c_axis]") {
  // One contact: the translation rests on it, so its added 0.1 mm per axis is the translation's.
  {
    const SyntheticScene scene = goodCellScene(3, 60.0, 1);
    HandEyeProblem p = makeSyntheticProblem(scene, 7);
    const SolveResult plain = solveHandEye(p);
    p.contact_covariance_mm2 = {Eigen::Matrix3d::Identity() * 0.01};
    const SolveResult weighed = solveHandEye(p);
    REQUIRE(plain.ok());
    REQUIRE(weighed.ok());
    REQUIRE(plain.uncertainty);
    REQUIRE(weighed.uncertainty);
    for (int i = 0; i < 3; ++i) {
      const double added = std::pow(weighed.uncertainty->translation_mm(i), 2) - std::pow(plain.uncertainty->translation_mm(i), 2);
      CHECK(added == Approx(0.01).epsilon(0.05));
    }
  }
  // Four contacts, the first moved 0.4 mm by a correction whose 1 sigma is 0.2 mm per axis: taken
  // as touched with that noise, it agrees; with the touch's noise alone it is left out.
  int left_out_plain = 0, left_out_weighed = 0;
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    const SyntheticScene scene = goodCellScene(3, 60.0, 4);
    HandEyeProblem p = makeSyntheticProblem(scene, seed);
    const SolveResult unmoved = solveHandEye(p);
    REQUIRE(unmoved.ok());
    p.contacts[0].base_mm += Eigen::Vector3d(0.4, 0.0, 0.0);
    const SolveResult plain = solveHandEye(p);
    p.contact_covariance_mm2.assign(p.contacts.size(), Eigen::Matrix3d::Zero());
    p.contact_covariance_mm2[0] = Eigen::Matrix3d::Identity() * 0.04;
    const SolveResult weighed = solveHandEye(p);
    REQUIRE(weighed.ok());
    INFO("seed " << seed);
    left_out_plain += plain.ok() && !plain.contacts[0].inlier ? 1 : 0;
    left_out_weighed += weighed.contacts[0].inlier ? 0 : 1;
    CHECK(weighed.contacts[0].disagreement_sigma < 3.0);
    // The touch noise measured from the contacts' scatter, each over its own variance: the 0.4 mm
    // lies within the moved contact's 0.2 mm, so no more than the touches' own is measured.
    CHECK(weighed.noise.contact.measured_mm < 0.06);
    // Weighed by its 0.2 mm (against 0.03 mm for the others) it moves the translation by a few
    // hundredths (through the rotation the contacts also inform), where an equal share would
    // move it by 0.1 mm.
    CHECK((weighed.translation_mm - unmoved.translation_mm).norm() < 0.05);
  }
  CHECK(left_out_plain >= 18);
  CHECK(left_out_weighed == 0);

  // A covariance list that does not match the contacts, or is no covariance, is invalid input.
  HandEyeProblem p = makeSyntheticProblem(goodCellScene(3, 60.0, 4), 3);
  p.contact_covariance_mm2 = {Eigen::Matrix3d::Identity()};
  CHECK(solveHandEye(p).status == Status::invalid_input);
  CHECK_THAT(solveHandEye(p).message, Catch::Matchers::Contains("contact_covariance_mm2 holds 1 matrices for 4 touches"));
  p.contact_covariance_mm2.assign(4, Eigen::Matrix3d::Zero());
  p.contact_covariance_mm2[2](1, 1) = -0.01;
  CHECK(solveHandEye(p).status == Status::invalid_input);
}
