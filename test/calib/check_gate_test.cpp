// The checks' gate (check_gate.h): chi-square quantiles, consistent checks pass, one gross check
// or a wrong calibration fails and is named; good synthetic cells pass over many draws.
#include "gantrycal/calib/common/check_gate.h"
#include "gantrycal/calib/eye_in_hand/hand_eye.h"
#include "gantrycal/calib/eye_in_hand/synthetic.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include <Eigen/Geometry>

#include <random>

using namespace gantrycal::calib;

namespace {

/// K checks on a 3 x 4 grid of markers 15 mm apart, predicted sigma 0.02 mm per axis, their errors
/// drawn from the predicted error (touch noise 0.03 mm) with `seed`.
SolveResult consistentChecks(int count, std::uint32_t seed) {
  SolveResult r;
  r.status = Status::ok;
  std::mt19937 rng(seed);
  const double sigma = std::sqrt(0.02 * 0.02 + 0.03 * 0.03);
  std::normal_distribution<double> noise(0.0, sigma);
  for (int k = 0; k < count; ++k) {
    CheckResult c;
    c.check = k;
    c.marker = k;
    c.captures = 3;
    c.measured_mm = Eigen::Vector3d(15.0 * (k % 4), 15.0 * (k / 4), 3.0);
    c.error_mm = Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    c.predicted_mm = c.measured_mm + c.error_mm;
    c.error_norm_mm = c.error_mm.norm();
    c.predicted_sigma_mm = Eigen::Vector3d::Constant(0.02);
    c.expected_error_mm = std::sqrt(3.0) * sigma;
    r.checks.push_back(c);
  }
  return r;
}

void setError(CheckResult& c, const Eigen::Vector3d& error) {
  c.error_mm = error;
  c.predicted_mm = c.measured_mm + error;
  c.error_norm_mm = error.norm();
}

}  // namespace

TEST_CASE("F quantiles by the incomplete beta function match the tables", "[calib][check_gate]") {
  // Closed forms: F(2, 2) has the CDF f / (1 + f), F(1, 1) the median 1.
  CHECK(fQuantile(0.9, 2, 2) == Approx(9.0).epsilon(1e-8));
  CHECK(fQuantile(0.999, 2, 2) == Approx(999.0).epsilon(1e-8));
  CHECK(fQuantile(0.5, 1, 1) == Approx(1.0).epsilon(1e-8));
  // Tables (e.g. NIST/SEMATECH e-Handbook 1.3.6.7.3): F(3, 7) 0.95 = 4.347, F(3, 10) 0.99 = 6.552,
  // F(5, 20) 0.999 = 6.461, F(1, 10) 0.95 = 4.965 (= t(10) 0.975 squared), F(3, 7) 0.999 = 18.77.
  CHECK(fQuantile(0.95, 3, 7) == Approx(4.3468).epsilon(1e-4));
  CHECK(fQuantile(0.99, 3, 10) == Approx(6.5523).epsilon(1e-4));
  CHECK(fQuantile(0.999, 5, 20) == Approx(6.4604).epsilon(1e-3));
  CHECK(fQuantile(0.95, 1, 10) == Approx(4.9646).epsilon(1e-4));
  CHECK(fQuantile(0.999, 3, 7) == Approx(18.77).epsilon(1e-3));
  CHECK(std::isnan(fQuantile(1.0, 3, 7)));
  CHECK(std::isnan(fQuantile(0.5, 0, 7)));
}

TEST_CASE("chi-square quantiles by Wilson-Hilferty are close to the exact ones", "[calib][check_gate]") {
  CHECK(normalQuantile(0.5) == Approx(0.0).margin(1e-12));
  CHECK(normalQuantile(0.999) == Approx(3.090232).epsilon(1e-6));
  // Tables (e.g. Abramowitz & Stegun 26.2): z_0.975 = 1.959963984540054, z_0.9999 = 3.719016485455709.
  CHECK(normalQuantile(0.975) == Approx(1.959963984540054).epsilon(1e-13));
  CHECK(normalQuantile(0.9999) == Approx(3.719016485455709).epsilon(1e-12));
  CHECK(normalQuantile(0.125) == -normalQuantile(0.875));  // 1 - 0.875 is exact
  CHECK(std::isnan(normalQuantile(0.0)));
  CHECK(std::isnan(normalQuantile(1.0)));
  CHECK(std::isnan(normalQuantile(std::nan(""))));
  // Exact: chi2(3) 0.9999 = 21.108, chi2(36) 0.999 = 67.985, chi2(48) 0.999 = 84.037.
  CHECK(chiSquareQuantile(0.9999, 3) == Approx(21.108).epsilon(0.04));
  CHECK(chiSquareQuantile(0.9999, 3) >= 21.108);
  CHECK(chiSquareQuantile(0.999, 36) == Approx(67.985).epsilon(0.005));
  CHECK(chiSquareQuantile(0.999, 48) == Approx(84.037).epsilon(0.005));
}

TEST_CASE("the normal quantile inverts the normal CDF to a double's precision, tails included", "[calib][check_gate]") {
  // Both sides of Acklam's 0.02425 switch, the far tail and the centre: z(p) within a few
  // rounding steps of the exact quantile, i.e. |Phi(z) - p| / phi(z) <= 4 (eps |z| + eps p / phi(z)):
  // a few ulps of z, plus what one ulp of p moves z by. (Abramowitz & Stegun 26.2.)
  constexpr double eps = std::numeric_limits<double>::epsilon();
  for (const double p : {1e-300, 1e-100, 1e-20, 1e-10, 1e-5, 1e-3, 0.02, 0.02425, 0.0243, 0.1, 0.3, 0.4999, 0.5}) {
    CAPTURE(p);
    const double z = normalQuantile(p);
    REQUIRE(std::isfinite(z));
    const double density = std::exp(-0.5 * z * z) / std::sqrt(2.0 * M_PI);
    const double phi_error = std::abs(0.5 * std::erfc(-z / std::sqrt(2.0)) - p);
    CHECK(phi_error / density <= 4.0 * (eps * std::abs(z) + eps * p / density));
  }
  // Monotone across the switch between the two forms.
  CHECK(normalQuantile(0.0242499) < normalQuantile(0.02425));
  CHECK(normalQuantile(0.02425) < normalQuantile(0.0242501));
}

TEST_CASE("checks consistent with their predicted error pass the gate", "[calib][check_gate]") {
  int failed = 0;
  for (std::uint32_t seed = 1; seed <= 200; ++seed) {
    const CheckGate gate = gateChecks(consistentChecks(12, seed).checks, {});
    REQUIRE(gate.evaluated == 12);
    CHECK(gate.dof == 33);
    failed += gate.pass() ? 0 : 1;
  }
  // At 0.999 and 0.9999 x 12 the false alarm rate is about 0.2 %.
  CHECK(failed <= 2);
  const CheckGate none = gateChecks(std::vector<CheckResult>{}, {});
  CHECK(none.verdict == CheckVerdict::not_evaluated);
  CHECK(none.pass());
}

TEST_CASE("one check 15 mm off fails the gate and is named first", "[calib][check_gate]") {
  SolveResult r = consistentChecks(12, 7);
  setError(r.checks[5], Eigen::Vector3d(15.0, 0.2, 0.0));  // a check written one marker off
  r.checks[2].captures = 0;                                 // a check not seen: not evaluated
  const CheckGate gate = gateChecks(r.checks, {});
  CHECK_FALSE(gate.pass());
  CHECK(gate.verdict == CheckVerdict::few_checks_off);
  CHECK(gate.evaluated == 11);
  REQUIRE(gate.off.size() == 1);
  CHECK(gate.off[0] == 5);
  CHECK(gate.worst.front() == 5);
  CHECK(gate.normalised[2] == 0.0);
  CHECK(gate.common_statistic > gate.common_threshold);
}

TEST_CASE("all checks off by a rotation of the calibration fail the gate as a whole", "[calib][check_gate]") {
  SolveResult r = consistentChecks(12, 3);
  // The calibration turned by 1 deg about base z around the board's middle: errors grow with
  // the distance from it (0.1 to 0.5 mm), far below the 15 mm of a wrong marker index.
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(1.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d centre(22.5, 15.0, 3.0);
  for (auto& c : r.checks) setError(c, c.error_mm + (turn - Eigen::Matrix3d::Identity()) * (c.measured_mm - centre));
  const CheckGate gate = gateChecks(r.checks, {});
  CHECK_FALSE(gate.pass());
  CHECK(gate.verdict == CheckVerdict::most_checks_off);
  CHECK(gate.statistic > gate.threshold);
  REQUIRE(gate.worst.size() == 12);
  CHECK(gate.normalised[static_cast<std::size_t>(gate.worst.front())] >=
        gate.normalised[static_cast<std::size_t>(gate.worst.back())]);

  SolveResult shifted = consistentChecks(12, 4);  // a wrong contact: every check 15 mm off
  for (auto& c : shifted.checks) setError(c, c.error_mm + Eigen::Vector3d(15.0, 0.0, 0.0));
  const CheckGate all = gateChecks(shifted.checks, {});
  CHECK(all.verdict == CheckVerdict::most_checks_off);
  // Shared by all, the shift is the common test's: no check stands out from the others.
  CHECK(all.off.empty());
  CHECK(all.common_statistic > all.common_threshold);
}

TEST_CASE("solves of good synthetic cells pass the gate over many draws", "[calib][check_gate]") {
  int failed = 0, evaluated = 0;
  for (const int contacts : {1, 4}) {
    const SyntheticScene scene = goodCellScene(3, 60.0, contacts);
    for (std::uint32_t seed = 1; seed <= 40; ++seed) {
      const SolveResult r = solveHandEye(makeSyntheticProblem(scene, seed));
      REQUIRE(r.ok());
      CheckGateOptions options;
      options.contact_sigma_mm = r.noise.contact.used_mm;
      const CheckGate gate = gateChecks(r.checks, options);
      ++evaluated;
      INFO("contacts " << contacts << " seed " << seed << ": T " << gate.statistic << " limit " << gate.threshold);
      failed += gate.pass() ? 0 : 1;
    }
  }
  CHECK(evaluated == 80);
  CHECK(failed <= 1);
}

TEST_CASE("the touch noise measured from the checks holds when the prediction's own error is as large as the "
          "touches'",
          "[calib][check_gate]") {
  // 16 checks whose prediction carries 0.04 mm per axis (e.g. a C axis's offset at the check's
  // angle) touched with 0.05 mm of noise against a prior of 0.03: the gate must measure the 0.05
  // (the median of the squared deviations is 0.4549 of their whole variance, not of the touch's
  // part alone) and name no good check as wrong beyond its quantile's rate.
  const double predicted = 0.04, touch = 0.05;
  double sum = 0.0;
  int failed = 0;
  const int draws = 2000;
  for (int seed = 1; seed <= draws; ++seed) {
    std::mt19937 rng(static_cast<std::uint32_t>(seed));
    std::normal_distribution<double> noise(0.0, std::hypot(predicted, touch));
    std::vector<CheckResult> checks(16);
    for (std::size_t k = 0; k < checks.size(); ++k) {
      CheckResult& c = checks[k];
      c.check = c.marker = static_cast<int>(k);
      c.captures = 3;
      c.measured_mm = Eigen::Vector3d(15.0 * static_cast<double>(k % 4), 15.0 * static_cast<double>(k / 4), 3.0);
      setError(c, Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
      c.predicted_sigma_mm = Eigen::Vector3d::Constant(predicted);
    }
    const CheckGate gate = gateChecks(checks, {});
    sum += gate.touch_measured_mm;
    failed += gate.pass() ? 0 : 1;
  }
  const double mean = sum / draws;
  INFO("mean measured touch noise " << mean << " mm, gate failed " << failed << " of " << draws);
  // About 0.0447 mm over many draws (16 checks: their deviations about their own median are a
  // little smaller than about the truth); 0.018 mm when each check's predicted variance was
  // subtracted before the median.
  CHECK(mean > 0.042);
  CHECK(mean < 0.048);
  // About 3 % of good draws fail (where the measured noise, a median of 48 squares, comes out low
  // by chance); 15 % did with the estimate that was 0.018 mm.
  CHECK(failed < draws / 20);

  // The predicted error alone explaining the scatter measures no touch noise beyond it.
  std::vector<CheckResult> quiet(8);
  for (std::size_t k = 0; k < quiet.size(); ++k) {
    quiet[k].captures = 2;
    quiet[k].predicted_sigma_mm = Eigen::Vector3d::Constant(0.1);
    setError(quiet[k], Eigen::Vector3d::Constant(0.001 * static_cast<double>(k)));
  }
  CHECK(gateChecks(quiet, {}).touch_measured_mm == 0.0);
}

TEST_CASE("a check off by a marker pitch or by 0.3 mm stands out among touches as noisy as their prior",
          "[calib][check_gate]") {
  // 16 checks, 0.01 mm predicted error, touches of the prior's 0.03 mm; one check off by 15 mm (a
  // wrong marker index) or by 0.3 mm in a random direction (a bad touch).
  auto named = [](double off_mm, int draws) {
    int found = 0;
    for (int seed = 1; seed <= draws; ++seed) {
      std::mt19937 rng(static_cast<std::uint32_t>(1000 + seed));
      std::normal_distribution<double> noise(0.0, std::hypot(0.01, 0.03));
      std::vector<CheckResult> checks(16);
      for (std::size_t k = 0; k < checks.size(); ++k) {
        checks[k].check = checks[k].marker = static_cast<int>(k);
        checks[k].captures = 3;
        setError(checks[k], Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
        checks[k].predicted_sigma_mm = Eigen::Vector3d::Constant(0.01);
      }
      Eigen::Vector3d direction(noise(rng), noise(rng), noise(rng));
      setError(checks[5], checks[5].error_mm + off_mm * direction.normalized());
      const CheckGate gate = gateChecks(checks, {});
      found += gate.verdict == CheckVerdict::few_checks_off && gate.off.size() == 1 && gate.off[0] == 5 ? 1 : 0;
    }
    return found;
  };
  CHECK(named(15.0, 200) == 200);
  CHECK(named(0.3, 200) >= 190);  // 0.3 mm is 5.8 of the 0.052 mm expected per check
}
