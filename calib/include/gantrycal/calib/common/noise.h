#pragma once
// Noise levels: the priors a user states for the cell, what the residuals measure, and the
// levels the solve uses (the larger of the two where the residuals have the degrees of freedom
// to measure it: a solve on a few captures cannot prove that a cell is better than its spec).
//
// A measured level s from nu degrees of freedom is a chi-square draw: nu s^2 / sigma^2 ~
// chi-square(nu). With few of them (the robot's noise from 3 captures: nu = 3) s is often far
// below the true sigma, and max(prior, s) then states a 1 sigma too small whenever the prior is
// low too. So the prior is tested against the measurement: when nu s^2 / prior^2 exceeds the
// 0.95 quantile of chi-square(nu) the data reject the prior as too low, the true level is above
// it and only s tells how far; the level used is then s with Student's allowance for its own
// uncertainty, s^2 nu / (nu - 2) (the variance of a t(nu) variable: an error standardised by s
// from nu degrees of freedom has that mean square). When the prior stands, max(prior, s) as
// before, so a right prior keeps an honest 1 sigma (docs/accuracy.md has the coverage figures).
#include <string>
#include <vector>

namespace gantrycal::calib {

/// 1-sigma noise per axis, mm. Defaults: a good structured-light cell.
struct NoiseModel {
  double sensor_sigma_mm = 0.01;   ///< a marker's 3D position in one capture (weight 1)
  double robot_sigma_mm = 0.01;    ///< a recorded robot position vs. where the TCP really was
  double contact_sigma_mm = 0.03;  ///< a touched marker's base position (touch repeatability)
  /// A marker's position error that repeats in every capture (extraction bias, print defects),
  /// per axis, mm: invisible in the displacements, it shifts a touched marker's prediction. The
  /// pipeline sets it from the board fit's residual (board_pitch.h); 0: none. Used only in the
  /// checks' predicted error.
  double marker_bias_sigma_mm = 0.0;
};

/// One noise level: prior, measured (when it could be) and the level used.
struct NoiseLevel {
  double prior_mm = 0.0;
  double measured_mm = 0.0;  ///< 0 when not measured (dof == 0)
  int dof = 0;               ///< degrees of freedom of the measurement
  double used_mm = 0.0;      ///< the level the solve's 1 sigma uses (noiseLevel)
  /// The point estimate, max(prior, measured) (the prior below the minimum dof): what the solve's
  /// refusals (moves too short for the noise) judge by, as before the allowance. A refusal judged
  /// by used_mm would leave out the runs whose measured level came out high and keep those where
  /// it came out low, the overconfident ones (docs/accuracy.md).
  double estimate_mm = 0.0;
  /// The measurement rejects the prior as too low (nu s^2 / prior^2 above the
  /// kPriorTestProbability quantile of chi-square(nu)); used_mm is then s sqrt(nu / (nu - 2)).
  bool prior_rejected = false;
  double prior_statistic = 0.0;  ///< nu s^2 / prior^2, chi-square(nu) when the prior is right
};

/// Probability of the one-sided test of a prior against its measurement (noise.h, top).
constexpr double kPriorTestProbability = 0.95;

/// The level used from a prior and a level measured from `dof` degrees of freedom: the prior
/// alone below `min_dof`; else, when the measurement rejects the prior as too low (and dof > 2),
/// measured * sqrt(dof / (dof - 2)); otherwise max(prior, measured).
NoiseLevel noiseLevel(double prior_mm, double measured_mm, int dof, int min_dof);

/// A noise level measured from residuals of different variances: the s (per axis, mm) at which
///
///   sum_i r2_i / (s^2 + v_i) = dof,
///
/// the chi-square of residuals i (r2_i: squared length, summed over their axes) whose variance
/// per axis is s^2 plus their other, known part v_i (e.g. a touch's noise s beside a marker's
/// own or a correction's). Bisection (the sum falls as s grows); 0 when the known parts alone
/// explain the residuals or dof <= 0. With every v_i equal it is sqrt(sum r2 / dof - v).
double noiseFromResiduals(const std::vector<double>& r2, const std::vector<double>& v, int dof);

/// Below this many degrees of freedom a rejected prior leaves the stated 1 sigma itself
/// uncertain by a factor the user should hear about (fewDofWarning).
constexpr int kFewNoiseDof = 6;

/// The warning is given only when the prior is rejected at this probability: a right prior then
/// warns in 1 run of 1000, and a prior off by 2x (samples/demo: robot 0.02 mm, prior 0.01 mm;
/// 3 nu s^2 / p^2 ~ 4 chi-square(3)) stays silent in most runs, while one off by 4x (robot 0.04 mm)
/// warns in about 4 of 5 (P(16 chi-square(3) > 16.3)).
constexpr double kPriorWarnProbability = 0.999;

/// When `level`'s prior is rejected at kPriorWarnProbability from fewer than kFewNoiseDof
/// degrees of freedom: a warning
/// naming `what` ("the robot's noise"), the two levels, how far the stated 1 sigma may still be
/// small (the allowance against the 0.05 quantile of chi-square(dof): sqrt((dof - 2) / q)), and
/// `fix` (what to do). Empty otherwise.
std::string fewDofWarning(const NoiseLevel& level, const std::string& what, const std::string& fix);

struct NoiseReport {
  NoiseLevel sensor;
  NoiseLevel robot;
  NoiseLevel contact;
};

}  // namespace gantrycal::calib
