// The C axis that turns the tool only (calib/c_axis/tool_axis.h, issue 29): the fit against the
// truth it was drawn from and its 1 sigma, an oracle handed the true marker positions, and every
// refusal.
#include "gantrycal/calib/angles.h"
#include "gantrycal/calib/c_axis/tool_axis.h"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using namespace gantrycal::calib;
using Catch::Matchers::Contains;

namespace {

/// A C axis: direction, the TCP's offset from it at C = 0 (perpendicular to it), the encoder's scale.
struct AxisTruth {
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d offset_mm = Eigen::Vector3d::Zero();
  double scale = 1.0;

  /// (1) of tool_axis.h: the TCP from the controller's position at C = c_deg.
  Eigen::Vector3d tcpOffsetAt(double c_deg) const {
    const Eigen::Vector3d a = -offset_mm;
    return a - Eigen::AngleAxisd(scale * radFromDeg(c_deg), direction) * a;
  }
};

/// An axis tilted `tilt_deg` towards `azimuth_deg` (from base +X), the TCP `radius_mm` off it
/// towards `offset_azimuth_deg`.
AxisTruth axisOf(double tilt_deg, double azimuth_deg, double radius_mm, double offset_azimuth_deg, double scale) {
  AxisTruth t;
  const Eigen::Vector3d lean(std::cos(radFromDeg(azimuth_deg)), std::sin(radFromDeg(azimuth_deg)), 0.0);
  t.direction = Eigen::AngleAxisd(radFromDeg(tilt_deg), Eigen::Vector3d::UnitZ().cross(lean).normalized()) *
                Eigen::Vector3d::UnitZ();
  Eigen::Vector3d off(std::cos(radFromDeg(offset_azimuth_deg)), std::sin(radFromDeg(offset_azimuth_deg)), 0.0);
  off -= t.direction * t.direction.dot(off);
  t.offset_mm = off.normalized() * radius_mm;
  t.scale = scale;
  return t;
}

/// Touches of each marker (fixed at `markers_base`) at each of `angles`: the controller's position
/// that puts the TCP on it, with the touch's and the robot's noise.
std::vector<CAxisTouch> touchesOf(const AxisTruth& truth, const std::vector<Eigen::Vector3d>& markers_base,
                                  const std::vector<double>& angles, std::mt19937& rng, double touch_sigma = 0.03,
                                  double robot_sigma = 0.01) {
  std::normal_distribution<double> touch(0.0, touch_sigma), robot(0.0, robot_sigma);
  std::vector<CAxisTouch> out;
  for (std::size_t m = 0; m < markers_base.size(); ++m) {
    for (const double c : angles) {
      const Eigen::Vector3d where = markers_base[m] + Eigen::Vector3d(touch(rng), touch(rng), touch(rng));
      CAxisTouch t;
      t.marker = static_cast<int>(m) * 10;
      t.c_deg = c;
      t.robot_mm = where - truth.tcpOffsetAt(c) + Eigen::Vector3d(robot(rng), robot(rng), robot(rng));
      out.push_back(t);
    }
  }
  return out;
}

const std::vector<Eigen::Vector3d> kTwoMarkers{{250.0, 320.0, 3.0}, {370.0, 410.0, 3.0}};
const std::vector<double> kEightAngles{0, 45, 90, 135, 180, 225, 270, 315};

}  // namespace

TEST_CASE("tool axis: the fit finds the axis, the offset and the encoder's scale it was drawn from",
          "[calib][c_axis]") {
  std::mt19937 rng(7);
  const AxisTruth truth = axisOf(0.4, 30.0, 25.0, -60.0, 1.002);
  const std::vector<CAxisTouch> touches = touchesOf(truth, kTwoMarkers, kEightAngles, rng);
  const ToolAxisResult r = solveToolAxis(touches);
  INFO(r.message);
  REQUIRE(r.ok());
  CHECK(r.angles == 8);
  CHECK(r.span_deg == Approx(315.0));
  CHECK(r.dof == 3 * 16 - 5 - 6);
  const double off_deg = std::acos(std::min(1.0, r.direction_base.dot(truth.direction))) * kDegPerRad;
  CHECK(off_deg < 4.0 * r.tilt_sigma_deg);
  CHECK(r.tilt_sigma_deg > 0.0);
  CHECK(r.tilt_sigma_deg < 0.05);
  CHECK(r.tilt_deg == Approx(0.4).margin(4.0 * r.tilt_sigma_deg));
  CHECK(r.tilt_azimuth_deg == Approx(30.0).margin(4.0 * r.tilt_sigma_deg / 0.4 * kDegPerRad));
  CHECK((r.offset_mm - truth.offset_mm).norm() < 5.0 * r.offset_sigma_mm);
  CHECK(r.radius_mm == Approx(25.0).margin(4.0 * r.radius_sigma_mm));
  CHECK(r.encoder_scale == Approx(1.002).margin(4.0 * r.encoder_scale_sigma));
  CHECK(r.encoder_scale_sigma < 5e-4);
  REQUIRE(r.marker_base_mm.size() == 2);
  CHECK((r.marker_base_mm[0] - kTwoMarkers[0]).norm() < 0.06);
  CHECK((r.marker_base_mm[1] - kTwoMarkers[1]).norm() < 0.06);
  CHECK(r.rms_mm < 0.08);
  // Where the TCP stands at other angles: as the truth.
  for (const double c : {37.5, 123.0, -80.0}) CHECK((r.tcpOffsetAt(c) - truth.tcpOffsetAt(c)).norm() < 0.05);
  // A scale 0.2 % off its 1 sigma of < 0.05 % is said.
  bool said = false;
  for (const auto& w : r.warnings) said = said || w.find("the C encoder reads 0.") != std::string::npos;
  CHECK(said);
}

TEST_CASE("tool axis: its 1 sigma covers the error, and it is within 1.25x an oracle handed the true marker "
          "positions for held-out touches",
          "[calib][c_axis]") {
  // docs/accuracy.md, "The C axis that turns the tool only": 300 draws (seeds 1-300) of an axis tilted 0.3 deg,
  // the TCP 20 mm off it, encoder scale 1; one marker touched at 6 angles over 300 deg (0, 60,
  // ..., 300), touch noise 0.03 mm, robot 0.01 mm. The error of each draw's tilt (2 dof), offset
  // (2) and scale (1) in units of the reported covariance: RMS Mahalanobis per dof near 1. The
  // oracle fits the same touches with the marker's true position held. Held-out: 20 touches of the
  // marker per draw at random C angles, the controller's position each predicts against the one
  // drawn (its touch noise included), RMS over all. The gate is set wide here: at its 0.999 a
  // right draw is refused one time in 1000, which the refusals' test covers.
  ToolAxisOptions options;
  options.gate_probability = 1.0 - 1e-9;
  const AxisTruth truth = axisOf(0.3, 120.0, 20.0, 10.0, 1.0);
  const std::vector<double> angles{0, 60, 120, 180, 240, 300};
  const std::vector<Eigen::Vector3d> marker{kTwoMarkers[0]};
  double mahalanobis = 0.0, ours_sq = 0.0, oracle_sq = 0.0, tilt_sq = 0.0, tilt_oracle_sq = 0.0;
  double offset_mahalanobis = 0.0;
  int draws = 0, held = 0;
  for (unsigned seed = 1; seed <= 300; ++seed) {
    std::mt19937 rng(seed);
    const std::vector<CAxisTouch> touches = touchesOf(truth, marker, angles, rng);
    const ToolAxisResult r = solveToolAxis(touches, options);
    INFO("seed " << seed << ": " << r.message);
    REQUIRE(r.ok());
    ToolAxisOptions with_truth = options;
    with_truth.known_marker_base_mm = {{0, marker[0]}};
    const ToolAxisResult o = solveToolAxis(touches, with_truth);
    REQUIRE(o.ok());
    CHECK(o.dof == 3 * 6 - 5);
    // The error in the covariance's parameters: tilt vector, a along the fit's plane axes, s.
    const Eigen::Vector3d lean = Eigen::Vector3d::UnitZ().cross(r.direction_base);
    const Eigen::Vector3d lean_true = Eigen::Vector3d::UnitZ().cross(truth.direction);
    const Eigen::Vector3d t_fit = lean.normalized() * std::asin(std::min(1.0, lean.norm()));
    const Eigen::Vector3d t_true = lean_true.normalized() * std::asin(std::min(1.0, lean_true.norm()));
    const Eigen::Matrix3d basis = Eigen::AngleAxisd(t_fit.norm(), t_fit.normalized()).toRotationMatrix();
    const Eigen::Vector3d da = -(r.offset_mm - truth.offset_mm);
    Eigen::Matrix<double, 5, 1> e;
    e << t_fit.x() - t_true.x(), t_fit.y() - t_true.y(), da.dot(basis.col(0)), da.dot(basis.col(1)),
        r.encoder_scale - truth.scale;
    mahalanobis += e.dot(r.covariance.ldlt().solve(e)) / 5.0;
    tilt_sq += std::pow(radFromDeg(r.tilt_deg) - radFromDeg(0.3), 2);
    tilt_oracle_sq += std::pow(radFromDeg(o.tilt_deg) - radFromDeg(0.3), 2);
    ++draws;
    std::uniform_real_distribution<double> any(-180.0, 180.0);
    for (int h = 0; h < 20; ++h) {
      const std::vector<CAxisTouch> one = touchesOf(truth, marker, {any(rng)}, rng);
      // Where the TCP stands at that angle against its covariance (tcpOffsetCovariance).
      const Eigen::Vector3d d = r.tcpOffsetAt(one[0].c_deg) - truth.tcpOffsetAt(one[0].c_deg);
      const Eigen::Matrix3d cov = r.tcpOffsetCovariance(one[0].c_deg) + 1e-12 * Eigen::Matrix3d::Identity();
      offset_mahalanobis += d.dot(cov.ldlt().solve(d)) / 3.0;
      const Eigen::Vector3d ours = r.robotFor(r.marker_base_mm[0], one[0].c_deg);
      const Eigen::Vector3d oracle = o.robotFor(marker[0], one[0].c_deg);
      ours_sq += (ours - one[0].robot_mm).squaredNorm();
      oracle_sq += (oracle - one[0].robot_mm).squaredNorm();
      ++held;
    }
  }
  const double rms = std::sqrt(mahalanobis / draws);
  const double ours = std::sqrt(ours_sq / held), oracle = std::sqrt(oracle_sq / held);
  std::ostringstream table;
  table << "tool axis over " << draws << " draws: RMS Mahalanobis per dof " << rms << "; tilt RMS error "
        << std::sqrt(tilt_sq / draws) * kDegPerRad << " deg (oracle " << std::sqrt(tilt_oracle_sq / draws) * kDegPerRad
        << "); held-out touches RMS " << ours << " mm (oracle " << oracle << ", ratio " << ours / oracle << ")";
  INFO(table.str());
  if (std::getenv("GANTRYCAL_PRINT_FIGURES")) std::printf("%s\n", table.str().c_str());
  const double offset_rms = std::sqrt(offset_mahalanobis / held);
  INFO("the TCP's offset at the held-out angles against tcpOffsetCovariance: RMS Mahalanobis per dof " << offset_rms);
  if (std::getenv("GANTRYCAL_PRINT_FIGURES")) {
    std::printf("tcpOffsetCovariance at %d held-out angles: RMS Mahalanobis per dof %.3f\n", held, offset_rms);
  }
  CHECK(rms > 0.75);
  CHECK(rms < 1.33);
  CHECK(offset_rms > 0.75);
  CHECK(offset_rms < 1.33);
  CHECK(ours / oracle <= 1.25);
  CHECK(std::sqrt(tilt_sq / draws) <= 1.25 * std::sqrt(tilt_oracle_sq / draws) + radFromDeg(0.002));
}

TEST_CASE("tool axis: touches noisier than their prior widen the 1 sigma, so that it still covers the error",
          "[calib][c_axis]") {
  // docs/accuracy.md, "The C axis that turns the tool only": 300 draws (seeds 1-300) as above, but
  // the touches scatter 0.05 mm per axis while their prior says 0.03 (a loose tip, a soft
  // marker). The gate is the default 0.999: beyond it, touches that all scatter alike are taken
  // as that noisy and the sigmas follow their scatter (Birge's ratio); where one touch alone
  // explains the excess, it is refused as a bad touch (a few draws: the price of too small a prior).
  const AxisTruth truth = axisOf(0.3, 120.0, 20.0, 10.0, 1.0);
  const std::vector<double> angles{0, 60, 120, 180, 240, 300};
  const std::vector<Eigen::Vector3d> marker{kTwoMarkers[0]};
  double mahalanobis = 0.0;
  int draws = 0, widened = 0, said = 0, refused = 0;
  for (unsigned seed = 1; seed <= 300; ++seed) {
    std::mt19937 rng(seed);
    const ToolAxisResult r = solveToolAxis(touchesOf(truth, marker, angles, rng, 0.05), ToolAxisOptions{});
    INFO("seed " << seed << ": " << r.message);
    if (!r.ok()) {
      // The worst touch alone explaining the excess over a prior that is too small.
      CHECK(r.status == ToolAxisStatus::touches_disagree);
      ++refused;
      continue;
    }
    const Eigen::Vector3d lean = Eigen::Vector3d::UnitZ().cross(r.direction_base);
    const Eigen::Vector3d lean_true = Eigen::Vector3d::UnitZ().cross(truth.direction);
    const Eigen::Vector3d t_fit = lean.normalized() * std::asin(std::min(1.0, lean.norm()));
    const Eigen::Vector3d t_true = lean_true.normalized() * std::asin(std::min(1.0, lean_true.norm()));
    const Eigen::Matrix3d basis = Eigen::AngleAxisd(t_fit.norm(), t_fit.normalized()).toRotationMatrix();
    const Eigen::Vector3d da = -(r.offset_mm - truth.offset_mm);
    Eigen::Matrix<double, 5, 1> e;
    e << t_fit.x() - t_true.x(), t_fit.y() - t_true.y(), da.dot(basis.col(0)), da.dot(basis.col(1)),
        r.encoder_scale - truth.scale;
    mahalanobis += e.dot(r.covariance.ldlt().solve(e)) / 5.0;
    ++draws;
    widened += r.touch_noise_factor > 1.0 ? 1 : 0;
    for (const auto& w : r.warnings) said += w.find("the touches scatter") != std::string::npos ? 1 : 0;
  }
  const double rms = std::sqrt(mahalanobis / draws);
  INFO("RMS Mahalanobis per dof " << rms << ", widened in " << widened << ", said in " << said << ", refused "
                                   << refused);
  if (std::getenv("GANTRYCAL_PRINT_FIGURES")) {
    std::printf("tool axis, touches 0.05 mm against a prior of 0.03: RMS Mahalanobis per dof %.3f over %d draws solved; "
                "widened in %d, said in %d; %d refused\n", rms, draws, widened, said, refused);
  }
  CHECK(rms > 0.75);
  CHECK(rms < 1.33);
  CHECK(widened > 200);      // the scatter is 1.6x the prior: nearly every draw measures it
  CHECK(said > 20);          // and beyond the gate it is said
  CHECK(refused <= 3);  // one touch taken for a bad one: at most the gate's share
}

TEST_CASE("tool axis: too few angles, a short arc, a TCP on the axis and a wrong angle are refused with what to do",
          "[calib][c_axis]") {
  std::mt19937 rng(11);
  const AxisTruth truth = axisOf(0.2, 0.0, 15.0, 0.0, 1.0);
  // Three angles.
  ToolAxisResult r = solveToolAxis(touchesOf(truth, kTwoMarkers, {0, 120, 240}, rng));
  CHECK(r.status == ToolAxisStatus::too_few_angles);
  CHECK_THAT(r.message, Contains("3 distinct C angles, 4 or more are needed"));
  // A short arc.
  r = solveToolAxis(touchesOf(truth, kTwoMarkers, {0, 20, 40, 60}, rng));
  CHECK(r.status == ToolAxisStatus::span_too_small);
  CHECK_THAT(r.message, Contains("cover 60.0 deg of the turn, 90 deg or more are needed"));
  // -170 and 170 are 20 deg apart.
  r = solveToolAxis(touchesOf(truth, kTwoMarkers, {-170, -175, 175, 170}, rng));
  CHECK(r.status == ToolAxisStatus::span_too_small);
  CHECK(r.span_deg == Approx(20.0));
  // Each marker touched twice: no circle.
  std::vector<CAxisTouch> pairs = touchesOf(truth, {kTwoMarkers[0]}, {0, 180}, rng);
  for (const auto& t : touchesOf(truth, {kTwoMarkers[1]}, {90, 270}, rng)) pairs.push_back({1, t.robot_mm, t.c_deg});
  r = solveToolAxis(pairs);
  CHECK(r.status == ToolAxisStatus::too_few_angles);
  CHECK_THAT(r.message, Contains("no marker is touched at 3 or more C angles"));
  // 90-180 deg: solved, with a warning.
  r = solveToolAxis(touchesOf(truth, kTwoMarkers, {0, 40, 80, 120}, rng));
  REQUIRE(r.ok());
  REQUIRE_FALSE(r.warnings.empty());
  CHECK_THAT(r.warnings.front(), Contains("the C angles cover 120.0 deg of the turn"));
  // The TCP on the axis.
  r = solveToolAxis(touchesOf(axisOf(0.2, 0.0, 0.0, 0.0, 1.0), kTwoMarkers, kEightAngles, rng));
  CHECK(r.status == ToolAxisStatus::tool_on_axis);
  CHECK_THAT(r.message, Contains("the TCP is on the C axis, nothing needs calibrating"));
  // A TCP 0.1 mm off the axis is not on it.
  r = solveToolAxis(touchesOf(axisOf(0.2, 0.0, 0.1, 0.0, 1.0), kTwoMarkers, kEightAngles, rng));
  CHECK(r.ok());
  CHECK(r.radius_mm == Approx(0.1).margin(4.0 * r.radius_sigma_mm));
  // One touch's C angle typed wrong (135 for 180).
  std::vector<CAxisTouch> touches = touchesOf(truth, kTwoMarkers, kEightAngles, rng);
  touches[4].c_deg = 135.0;
  r = solveToolAxis(touches);
  CHECK(r.status == ToolAxisStatus::touches_disagree);
  CHECK_THAT(r.message, Contains("touch 5 (marker 0 at C = 135.00 deg) stands out") && Contains("touch it again"));
  CHECK(r.worst_touch == 4);
  // One marker at 6 angles, one touch 1 mm off (32 sigma of the 0.03 mm noise; a C angle 3 deg off
  // at 20 mm): it stands out against the others and is named, over 20 draws. With 7 dof left a
  // touch 0.2 mm off cannot be told from touches that are all noisier: then the solve is not
  // confident about it -- the offset's error at C = 180 within 3 of its (widened) sigma.
  for (unsigned seed = 1; seed <= 20; ++seed) {
    std::mt19937 draw(seed);
    const std::vector<CAxisTouch> six = touchesOf(truth, {kTwoMarkers[0]}, {0, 60, 120, 180, 240, 300}, draw);
    const std::size_t bad = seed % 6;
    const Eigen::Vector3d along(seed % 2 ? 1.0 : -1.0, seed % 3 ? 0.5 : -0.5, 0.0);
    std::vector<CAxisTouch> gross = six;
    gross[bad].robot_mm += 1.0 * along.normalized();
    const ToolAxisResult off = solveToolAxis(gross);
    INFO("seed " << seed << ": " << off.message);
    CHECK(off.status == ToolAxisStatus::touches_disagree);
    CHECK(off.worst_touch == static_cast<int>(bad));
    CHECK_THAT(off.message, Contains("stands out") && Contains("touch it again"));
    std::vector<CAxisTouch> slight = six;
    slight[bad].robot_mm += 0.2 * along.normalized();
    const ToolAxisResult near = solveToolAxis(slight);
    if (near.ok()) {
      const Eigen::Vector3d d = near.tcpOffsetAt(180.0) - truth.tcpOffsetAt(180.0);
      const Eigen::Matrix3d cov = near.tcpOffsetCovariance(180.0) + 1e-12 * Eigen::Matrix3d::Identity();
      CHECK(std::sqrt(d.dot(cov.ldlt().solve(d)) / 3.0) < 3.0);
    } else {
      CHECK(near.status == ToolAxisStatus::touches_disagree);
    }
  }
  // Touches all scattering 4 times their noise: no one stands out, refused as such.
  {
    std::mt19937 draw(5);
    const ToolAxisResult noisy = solveToolAxis(touchesOf(truth, kTwoMarkers, kEightAngles, draw, 0.12, 0.04));
    CHECK(noisy.status == ToolAxisStatus::touches_disagree);
    CHECK_THAT(noisy.message, Contains("no one touch stands out") && Contains("seated firmly"));
  }
  // A marker touched once is not used, and said.
  touches = touchesOf(truth, kTwoMarkers, kEightAngles, rng);
  touches.push_back({99, {100, 100, 3}, 10.0});
  r = solveToolAxis(touches);
  REQUIRE(r.ok());
  CHECK_FALSE(r.used.back());
  bool said = false;
  for (const auto& w : r.warnings) said = said || w.find("marker 99 is touched once") != std::string::npos;
  CHECK(said);
  // Not a number; none.
  touches.back().c_deg = std::nan("");
  CHECK(solveToolAxis(touches).status == ToolAxisStatus::invalid_input);
  CHECK(solveToolAxis({}).status == ToolAxisStatus::invalid_input);
}

TEST_CASE("tool axis: C counted the other way is found and said, the offset still right", "[calib][c_axis]") {
  std::mt19937 rng(5);
  const AxisTruth truth = axisOf(0.1, 200.0, 30.0, 45.0, -1.0);
  const ToolAxisResult r = solveToolAxis(touchesOf(truth, kTwoMarkers, kEightAngles, rng));
  INFO(r.message);
  REQUIRE(r.ok());
  CHECK(r.encoder_scale == Approx(-1.0).margin(1e-3));
  CHECK((r.offset_mm - truth.offset_mm).norm() < 0.1);
  bool said = false;
  for (const auto& w : r.warnings) said = said || w.find("C counts the other way") != std::string::npos;
  CHECK(said);
  for (const auto& w : r.warnings) CHECK(w.find("the C encoder reads") == std::string::npos);  // -1 is no scale error
}

namespace {

/// The axis of (tilt_x, tilt_y rad, a_1, a_2 mm, s), as tool_axis.h parametrizes its covariance.
ToolAxisResult axisOf(const Eigen::Matrix<double, 5, 1>& x) {
  const Eigen::Vector3d tilt(x(0), x(1), 0.0);
  const Eigen::Matrix3d basis =
      tilt.norm() > 0.0 ? Eigen::AngleAxisd(tilt.norm(), tilt.normalized()).toRotationMatrix() : Eigen::Matrix3d::Identity();
  ToolAxisResult a;
  a.status = ToolAxisStatus::ok;
  a.direction_base = basis.col(2);
  a.offset_mm = -(x(2) * basis.col(0) + x(3) * basis.col(1));
  a.encoder_scale = x(4);
  return a;
}

}  // namespace

TEST_CASE("tool axis: a point carried by the turning part goes about the axis, its covariance the axis's through "
          "the turn", "[calib][c_axis]") {
  Eigen::Matrix<double, 5, 1> x;
  x << 0.004, -0.003, -20.0, 8.0, 1.002;
  ToolAxisResult a = axisOf(x);
  // A covariance with correlations (positive definite).
  Eigen::Matrix<double, 5, 5> l = Eigen::Matrix<double, 5, 5>::Zero();
  l.diagonal() << 1e-4, 2e-4, 0.02, 0.03, 1e-4;
  l(2, 0) = 1e-3;
  l(4, 3) = 2e-5;
  a.covariance = l * l.transpose();
  const Eigen::Vector3d w(40.0, -70.0, 55.0);
  // At C = 0 the point stays; the turn keeps its distance from the axis and its height along it.
  CHECK((a.carriedAt(w, 0.0) - w).norm() < 1e-12);
  CHECK(a.carriedCovariance(w, 0.0).norm() < 1e-18);
  const Eigen::Vector3d axis_point = -a.offset_mm;
  for (const double c : {37.5, 90.0, -150.0}) {
    const Eigen::Vector3d moved = a.carriedAt(w, c);
    const Eigen::Vector3d u = a.direction_base;
    auto across = [&](const Eigen::Vector3d& p) {
      const Eigen::Vector3d d = p - axis_point;
      return Eigen::Vector3d(d - d.dot(u) * u);
    };
    CHECK(across(moved).norm() == Approx(across(w).norm()).epsilon(1e-12));
    CHECK((moved - axis_point).dot(u) == Approx((w - axis_point).dot(u)).epsilon(1e-12));
    // The turn seen between the two: s c about u.
    const double seen = std::atan2(u.dot(across(w).cross(across(moved))), across(w).dot(across(moved)));
    CHECK(seen == Approx(std::remainder(radFromDeg(1.002 * c), 2.0 * 3.14159265358979323846)).epsilon(1e-9));
    // The covariance against the Jacobian by central differences.
    Eigen::Matrix<double, 3, 5> jacobian;
    for (int i = 0; i < 5; ++i) {
      const double h = i == 2 || i == 3 ? 1e-4 : 1e-7;
      Eigen::Matrix<double, 5, 1> up = x, down = x;
      up(i) += h;
      down(i) -= h;
      jacobian.col(i) = (axisOf(up).carriedAt(w, c) - axisOf(down).carriedAt(w, c)) / (2.0 * h);
    }
    const Eigen::Matrix3d expected = jacobian * a.covariance * jacobian.transpose();
    INFO("C = " << c);
    CHECK((a.carriedCovariance(w, c) - expected).norm() < 1e-6 * expected.norm());
    // turnAt is the rotation carriedAt applies.
    CHECK((a.turnAt(c) * (w - axis_point) + axis_point - moved).norm() < 1e-9);
  }
}
