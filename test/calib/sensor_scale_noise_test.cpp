// The sensor-scale test against the robot noise it rests on (sensor_scale.h, (7)): with 3
// captures and the robot noisier than its prior, an exact sensor must not be "corrected" (nor a
// fixed one refused) beyond the test's false-alarm rate, while a real 0.5 % scale at the demo's
// noise is still found.
#include "gantrycal/calib/eye_in_hand/hand_eye.h"
#include "gantrycal/calib/eye_in_hand/sensor_scale.h"
#include "gantrycal/calib/eye_in_hand/synthetic.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <string>

using namespace gantrycal::calib;

namespace {

/// Over `draws` draws of the good cell (`captures`, 60 mm moves as samples/demo), its robot and
/// touch noise `factor` times the default priors (0.01 / 0.03 mm), the solve told the defaults
/// (or, `priors_right`, the cell's): how often the automatic mode corrected the sensor and the
/// fixed mode refused it, and the scale's spread against its stated sigma.
struct ScaleAlarms {
  int draws = 0, corrected = 0, refused = 0;
  double z_sq = 0.0;           // ((sensor_vs_robot - truth) / sigma)^2, summed
  double robot_chi2 = 0.0;     // nu s^2 / sigma^2 of the robot level the solve ended with, summed
  int robot_chi2_draws = 0;
  double zRms() const { return std::sqrt(z_sq / std::max(1, draws)); }
  double robotChi2Mean() const { return robot_chi2 / std::max(1, robot_chi2_draws); }
};

ScaleAlarms scaleAlarms(int captures, double factor, bool priors_right, double stretch, int draws,
                        std::uint32_t first_seed) {
  SyntheticScene scene = goodCellScene(captures);
  scene.robot_sigma_mm *= factor;
  scene.contact_sigma_mm *= factor;
  scene.sensor_stretch = stretch * Eigen::Matrix3d::Identity();
  SolveOptions automatic;
  if (priors_right) {
    automatic.noise.robot_sigma_mm = scene.robot_sigma_mm;
    automatic.noise.contact_sigma_mm = scene.contact_sigma_mm;
  }
  SolveOptions fixed = automatic;
  fixed.sensor_scale.mode = SensorScaleMode::fixed;
  ScaleAlarms a;
  for (int i = 0; i < draws; ++i) {
    const HandEyeProblem problem = makeSyntheticProblem(scene, first_seed + static_cast<std::uint32_t>(i));
    const SolveResult r = solveHandEye(problem, automatic);
    ++a.draws;
    a.corrected += r.sensor_correction.applied ? 1 : 0;
    if (r.sensor_scale && r.sensor_scale->sigma > 0.0) {
      a.z_sq += std::pow((r.sensor_scale->sensor_vs_robot - stretch) / r.sensor_scale->sigma, 2);
    }
    if (r.noise.robot.dof > 0) {
      a.robot_chi2 += r.noise.robot.dof * std::pow(r.noise.robot.measured_mm / scene.robot_sigma_mm, 2);
      ++a.robot_chi2_draws;
    }
    a.refused += solveHandEye(problem, fixed).status == Status::sensor_scale_mismatch ? 1 : 0;
  }
  return a;
}

constexpr int kDraws = 300;
constexpr std::uint32_t kSeed = 31000;

}  // namespace

TEST_CASE("3 captures with the robot 4x its prior: an exact sensor is rarely corrected or refused",
          "[calib][scale][noise]") {
  // The scale's sigma rests on the robot level measured after its correction (2 of the 3 robot
  // degrees of freedom left): (scale - 1) / sigma is then a t(2) variable, P(|t_2| > 5) = 3.8 %
  // at most. On the prior alone (4x low) it was P(|N(0,1)| > 5 / 4) = 21 %.
  const ScaleAlarms a = scaleAlarms(3, 4.0, false, 1.0, kDraws, kSeed);
  INFO("corrected " << a.corrected << ", refused (fixed) " << a.refused << " of " << a.draws << ", scale z RMS "
                    << a.zRms() << ", robot nu s^2 / sigma^2 mean " << a.robotChi2Mean());
  CHECK(a.corrected < kDraws / 20);
  CHECK(a.refused < kDraws / 20);
  // The robot level's chi-square(3) statistic averages 3 when no scale absorbed one of its dof.
  CHECK(a.robotChi2Mean() > 2.6);
}

TEST_CASE("3 captures at twice the prior or with right priors: an exact sensor is left alone",
          "[calib][scale][noise]") {
  for (const auto& [factor, right] : {std::pair{2.0, false}, std::pair{1.0, true}, std::pair{4.0, true}}) {
    const ScaleAlarms a = scaleAlarms(3, factor, right, 1.0, kDraws, kSeed);
    INFO("noise x" << factor << (right ? " priors right" : " default priors") << ": corrected " << a.corrected
                   << ", refused " << a.refused << " of " << a.draws << ", scale z RMS " << a.zRms());
    CHECK(a.corrected < kDraws / 20);
    CHECK(a.refused < kDraws / 20);
  }
}

TEST_CASE("3 captures at the demo's noise: a sensor 0.5 % short is still corrected in every draw",
          "[calib][scale][noise]") {
  // samples/demo's robot: 0.02 mm against the 0.01 mm prior. 0.5 % of 60 mm moves is ~17 of the
  // scale's true sigmas (0.02 mm / sqrt(4800 mm^2)); the t(2) test misses it with P(chi2_2 > 23).
  const ScaleAlarms half = scaleAlarms(3, 2.0, false, 0.995, kDraws, kSeed);
  INFO("0.5 % short: corrected " << half.corrected << ", refused " << half.refused << " of " << half.draws);
  CHECK(half.corrected == kDraws);
  CHECK(half.refused == kDraws);
  // 1 % at 4x the prior (~17 true sigmas too): at least 95 %.
  const ScaleAlarms one = scaleAlarms(3, 4.0, false, 0.99, kDraws, kSeed);
  INFO("1 % short at x4: corrected " << one.corrected << ", refused " << one.refused);
  CHECK(one.corrected >= kDraws * 95 / 100);
  CHECK(one.refused >= kDraws * 95 / 100);
}

// The figures of docs/accuracy.md ("The robot as the ruler"): test_calib "[.scale_noise_report]".
TEST_CASE("sensor scale false-alarm report", "[.scale_noise_report]") {
  std::printf("| captures | robot noise / prior | sensor | corrected (auto) | refused (fixed) | scale z RMS | robot nu s^2 / sigma^2 |\n"
              "|---|---|---|---|---|---|---|\n");
  struct Row { int captures; double factor; bool right; double stretch; };
  for (const Row& row : {Row{3, 4.0, false, 1.0}, Row{3, 2.0, false, 1.0}, Row{3, 1.0, true, 1.0}, Row{3, 4.0, true, 1.0},
                         Row{4, 4.0, false, 1.0}, Row{6, 4.0, false, 1.0}, Row{3, 2.0, false, 0.995},
                         Row{3, 4.0, false, 0.995}, Row{3, 4.0, false, 0.99}}) {
    const ScaleAlarms a = scaleAlarms(row.captures, row.factor, row.right, row.stretch, 600, kSeed);
    std::printf("| %d | x%.0f%s | %.3f | %d / %d | %d / %d | %.2f | %.2f |\n", row.captures, row.factor,
                row.right ? " (prior right)" : "", row.stretch, a.corrected, a.draws, a.refused, a.draws, a.zRms(),
                a.robotChi2Mean());
  }
}

TEST_CASE("a correction whose sigma rests on 2 robot dof says so, one from 4 captures does not",
          "[calib][scale][noise]") {
  for (const int captures : {3, 4}) {
    SyntheticScene scene = goodCellScene(captures);
    scene.robot_sigma_mm *= 2.0;
    scene.sensor_stretch = 0.995 * Eigen::Matrix3d::Identity();
    const SolveResult r = solveHandEye(makeSyntheticProblem(scene, 5));
    INFO(captures << " captures: " << (r.warnings.empty() ? std::string("no warning") : r.warnings.front().message));
    REQUIRE(r.sensor_correction.applied);
    REQUIRE(r.sensor_scale);
    CHECK(r.sensor_scale->robot_dof == 3 * (captures - 1) - 3 - 1);
    REQUIRE_FALSE(r.warnings.empty());
    const bool said = r.warnings.front().message.find("rests on the robot's noise from only 2 degrees of freedom") !=
                      std::string::npos;
    CHECK(said == (captures == 3));
  }
}
