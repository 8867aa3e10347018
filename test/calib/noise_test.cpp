// Noise levels against their priors (noise.h): the prior tested against the measurement by
// chi-square(nu), Student's allowance when the data reject it, and the warning that says when
// the stated 1 sigma rests on few degrees of freedom (issue 12, part 9).
#include "gantrycal/calib/common/check_gate.h"
#include "gantrycal/calib/eye_in_hand/hand_eye.h"
#include "gantrycal/calib/common/noise.h"
#include "gantrycal/calib/eye_in_hand/synthetic.h"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

using namespace gantrycal::calib;

namespace {

// Moves long enough that the rotation's 1 sigma stays below the solve's 0.1 deg limit at 4x the
// noise: refused draws would be those whose measured noise came out high, and the survivors'
// coverage biased.
constexpr double kMoveMm = 150.0;

/// RMS of error / sigma over draws (rotation angle over rotation_deg; each translation axis over
/// its sigma) and how often the few-degrees-of-freedom warning was given.
struct Coverage {
  int draws = 0;
  int failed = 0;
  int warned = 0;
  std::string first_failure;
  double rotation_z_sq = 0.0;
  double translation_z_sq = 0.0;
  // The rotation's 1 sigma is proportional to the robot's level here (the sensor's share is
  // below 1 %): rotation_deg * estimate_mm / used_mm is what max(prior, measured) would state.
  double rotation_z_sq_max_rule = 0.0;

  int ok() const { return draws - failed; }
  double rotationRms() const { return std::sqrt(rotation_z_sq / ok()); }
  double rotationRmsMaxRule() const { return std::sqrt(rotation_z_sq_max_rule / ok()); }
  double translationRms() const { return std::sqrt(translation_z_sq / (3.0 * ok())); }
  double warnedRate() const { return static_cast<double>(warned) / ok(); }
};

bool fewDofWarned(const SolveResult& r) {
  return std::any_of(r.warnings.begin(), r.warnings.end(), [](const gantrycal::calib::Warning& w) {
    return w.message.find("degrees of freedom and is above its prior") != std::string::npos;
  });
}

/// The good cell with `captures` captures, its robot and touch noise `factor` times the default
/// priors (0.01 / 0.03 mm); with `priors_right` the solve is told the cell's noise.
Coverage monteCarlo(int captures, double factor, bool priors_right, int draws, std::uint32_t first_seed,
                    double move_mm = kMoveMm) {
  SyntheticScene scene = goodCellScene(captures, move_mm);
  scene.robot_sigma_mm *= factor;
  scene.contact_sigma_mm *= factor;
  scene.check_markers.clear();  // the checks' gate is not what is measured here
  SolveOptions options;
  if (priors_right) {
    options.noise.robot_sigma_mm = scene.robot_sigma_mm;
    options.noise.contact_sigma_mm = scene.contact_sigma_mm;
  }
  Coverage c;
  for (int i = 0; i < draws; ++i) {
    const SolveResult r = solveHandEye(makeSyntheticProblem(scene, first_seed + static_cast<std::uint32_t>(i)), options);
    ++c.draws;
    if (!r.ok() || !r.uncertainty) {
      ++c.failed;
      if (c.first_failure.empty()) c.first_failure = r.message;
      continue;
    }
    const double angle = rotationErrorDeg(r.rotation, scene.tool_R_sensor);
    c.rotation_z_sq += std::pow(angle / r.uncertainty->rotation_deg, 2);
    c.rotation_z_sq_max_rule +=
        std::pow(angle * r.noise.robot.used_mm / (r.uncertainty->rotation_deg * r.noise.robot.estimate_mm), 2);
    for (int k = 0; k < 3; ++k) {
      c.translation_z_sq += std::pow((r.translation_mm(k) - scene.tool_t_sensor_mm(k)) / r.uncertainty->translation_mm(k), 2);
    }
    if (fewDofWarned(r)) ++c.warned;
  }
  return c;
}

constexpr int kDraws = 300;
constexpr std::uint32_t kSeed = 12900;

}  // namespace

TEST_CASE("a noise level keeps its prior below the minimum dof and when the data do not reject it", "[calib][noise]") {
  const NoiseLevel few = noiseLevel(0.01, 0.05, 2, 3);
  CHECK(few.used_mm == 0.01);
  CHECK_FALSE(few.prior_rejected);
  // Below the prior: the prior (a few captures cannot prove the cell better than its spec).
  const NoiseLevel below = noiseLevel(0.01, 0.006, 3, 3);
  CHECK(below.used_mm == 0.01);
  CHECK_FALSE(below.prior_rejected);
  // Above the prior but within chi-square(3)'s 0.95 quantile (3 s^2 / p^2 = 3 * 2.25 = 6.75 < 7.8):
  // the larger of the two, as before.
  const NoiseLevel above = noiseLevel(0.01, 0.015, 3, 3);
  CHECK_FALSE(above.prior_rejected);
  CHECK(above.used_mm == 0.015);
  CHECK(fewDofWarning(above, "the robot's noise", "fix").empty());
}

TEST_CASE("a prior the data reject is replaced by the measured level with Student's allowance", "[calib][noise]") {
  // nu s^2 / p^2 = 3 * 16 = 48, far above chi-square(3)'s 0.95 quantile: s sqrt(3 / 1).
  const NoiseLevel robot = noiseLevel(0.01, 0.04, 3, 3);
  CHECK(robot.prior_rejected);
  CHECK(robot.used_mm == Approx(0.04 * std::sqrt(3.0)));
  // The threshold is the quantile itself: just above and just below it.
  const double q = chiSquareQuantile(kPriorTestProbability, 6);
  CHECK(noiseLevel(0.01, 0.01 * std::sqrt(q / 6.0) * 1.001, 6, 3).prior_rejected);
  CHECK_FALSE(noiseLevel(0.01, 0.01 * std::sqrt(q / 6.0) * 0.999, 6, 3).prior_rejected);
  // Many degrees of freedom: the allowance vanishes (sqrt(300 / 298)).
  CHECK(noiseLevel(0.01, 0.04, 300, 10).used_mm == Approx(0.04).epsilon(0.004));
}

TEST_CASE("the warning names the few degrees of freedom, both levels and the fix, only below 6 dof", "[calib][noise]") {
  const std::string w = fewDofWarning(noiseLevel(0.01, 0.041, 3, 3), "the robot's noise",
                                      "add a capture (4 or more) or set solve.robot_sigma_mm to the robot's repeatability");
  INFO(w);
  CHECK(w.find("the robot's noise was measured from only 3 degrees of freedom and is above its prior (0.041 vs 0.010 mm)") == 0);
  CHECK(w.find("may still be up to about 1.7x small") != std::string::npos);
  CHECK(w.find("set solve.robot_sigma_mm") != std::string::npos);
  // Twice the prior (samples/demo's robot, 0.021 vs 0.010 mm: 3 s^2 / p^2 = 13.2): rejected at
  // 0.95 and used with the allowance, but below chi-square(3)'s 0.999 quantile (16.3): silent.
  const NoiseLevel twice = noiseLevel(0.01, 0.021, 3, 3);
  CHECK(twice.prior_rejected);
  CHECK(fewDofWarning(twice, "the robot's noise", "fix").empty());
  // 6 degrees of freedom (4 captures) measure it well enough (docs/accuracy.md): no warning.
  CHECK(fewDofWarning(noiseLevel(0.01, 0.041, 6, 3), "the robot's noise", "fix").empty());
}

TEST_CASE("3 captures with the robot 4x its prior: the 1 sigma stays near honest and the warning says why",
          "[calib][noise][uncertainty]") {
  // Robot 0.04 mm and touches 0.12 mm against the default priors 0.01 / 0.03 mm: the robot's
  // noise is measured from 3 degrees of freedom (a chi-square(3) draw: E[min(16, 3 / chi2_3)] = 2.3
  // is the mean square of error / sigma that max(prior, measured) gives).
  const Coverage c = monteCarlo(3, 4.0, false, kDraws, kSeed);
  INFO("rotation RMS(err/sigma) " << c.rotationRms() << " (max(prior, measured): " << c.rotationRmsMaxRule()
                                  << "), translation " << c.translationRms() << ", warned " << c.warned << " of "
                                  << c.ok() << ", failed " << c.failed);
  CHECK(c.failed < kDraws / 20);
  // What is left above 1 are the draws whose 3-dof level came out below the prior (then the prior
  // stands, 4x low): no rule on these data can tell them. max(prior, measured) gave ~1.8 here.
  CHECK(c.rotationRms() < 1.55);
  CHECK(c.rotationRms() < c.rotationRmsMaxRule() - 0.2);
  CHECK(c.rotationRms() > 0.8);
  CHECK(c.translationRms() < 1.35);
  // The warning's test rejects the prior in ~80 % of the draws (P(chi2_3 > 16.3 / 16)).
  CHECK(c.warnedRate() > 0.65);
}

TEST_CASE("3 captures with right priors: the 1 sigma is honest and the warning stays silent in most draws",
          "[calib][noise][uncertainty]") {
  for (const double factor : {1.0, 4.0}) {
    const Coverage c = monteCarlo(3, factor, true, kDraws, kSeed);
    INFO("noise x" << factor << ": rotation RMS(err/sigma) " << c.rotationRms() << ", translation "
                   << c.translationRms() << ", warned " << c.warned << " of " << c.ok() << ", failed " << c.failed);
    CHECK(c.failed == 0);
    CHECK(c.rotationRms() > 0.8);
    CHECK(c.rotationRms() < 1.2);
    CHECK(c.translationRms() > 0.8);
    CHECK(c.translationRms() < 1.2);
    // A right prior is rejected by the warning's test with probability 0.001 by construction.
    CHECK(c.warnedRate() < 0.02);
  }
}

TEST_CASE("4 or more captures measure the robot's noise: no warning", "[calib][noise]") {
  const Coverage c = monteCarlo(4, 4.0, false, 100, kSeed);
  INFO("rotation RMS(err/sigma) " << c.rotationRms() << ", failed " << c.failed);
  CHECK(c.warned == 0);
  CHECK(c.rotationRms() < 1.3);
}

// The figures behind the rule (noise.h): test_calib "[.noise_report]".
TEST_CASE("noise-level coverage report", "[.noise_report]") {
  std::printf("| captures | robot, touch noise / default priors | priors | failed | RMS(err/sigma) rotation | "
              "RMS(err/sigma) translation | warned | rotation with max(prior, measured) |\n|---|---|---|---|---|---|---|---|\n");
  for (const int captures : {3, 4, 6}) {
    for (const auto& [factor, right] : {std::pair{1.0, false}, {2.0, false}, {4.0, false}, {4.0, true}}) {
      const Coverage c = monteCarlo(captures, factor, right, 1000, kSeed);
      std::printf("| %d | x%.0f | %s | %d | %.2f | %.2f | %d / %d | %.2f |\n", captures, factor,
                  right ? "right" : "default", c.failed, c.rotationRms(), c.translationRms(), c.warned, c.ok(),
                  c.rotationRmsMaxRule());
      if (!c.first_failure.empty()) std::printf("first failure: %s\n", c.first_failure.substr(0, 200).c_str());
    }
  }
}


TEST_CASE("a noise level from residuals of different known variances solves their chi-square", "[calib][noise]") {
  // Equal known parts: the familiar sqrt(sum r2 / dof - v).
  CHECK(noiseFromResiduals({0.01, 0.02, 0.03}, {0.001, 0.001, 0.001}, 6) ==
        Approx(std::sqrt(0.06 / 6 - 0.001)).epsilon(1e-9));
  // Unequal: a residual within its own large variance does not raise the level of the others.
  const std::vector<double> r2{0.0027, 0.0027, 0.0027, 1.0};
  const std::vector<double> v{0.0, 0.0, 0.0, 0.25};
  const double s = noiseFromResiduals(r2, v, 9);
  double chi = 0.0;
  for (std::size_t i = 0; i < r2.size(); ++i) chi += r2[i] / (s * s + v[i]);
  CHECK(chi == Approx(9.0).epsilon(1e-9));
  CHECK(s < 0.05);  // the equal-variance formula (sum / dof - mean v) would give 0.22 mm
  // Nothing beyond the known parts, no degrees of freedom, or nothing to measure: 0.
  CHECK(noiseFromResiduals({0.001, 0.001}, {0.01, 0.01}, 3) == 0.0);
  CHECK(noiseFromResiduals({0.1}, {0.0}, 0) == 0.0);
  CHECK(noiseFromResiduals({}, {}, 3) == 0.0);
}
