// The sensor that turns with the tool (calib/c_axis/sensor_after_c.h, issue 29): the solve against
// the truth it was drawn from, its 1 sigma (Mahalanobis over many draws), held-out touches at
// random C angles against an oracle handed the true marker positions, and every refusal.
#include "gantrycal/calib/angles.h"
#include "gantrycal/calib/c_axis/sensor_after_c.h"
#include "gantrycal/calib/c_axis/turned_numbering.h"
#include "gantrycal/calib/conventions.h"
#include "gantrycal/calib/eye_in_hand/synthetic.h"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

using namespace gantrycal::calib;
using Catch::Matchers::Contains;

namespace {

/// A cell whose sensor and TCP turn with C: goodCellScene's sensor and board, an axis tilted
/// `tilt_deg`, the TCP `radius_mm` off it, the encoder's `scale`.
struct AfterCCell {
  SyntheticScene scene = goodCellScene(3, 60.0, 4);
  Eigen::Vector3d u = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d a = Eigen::Vector3d::Zero();  ///< the axis through p + a (a perpendicular to u)
  double scale = 1.0;
  double sensor_sigma_mm = 0.01;
  double robot_sigma_mm = 0.01;
  double contact_sigma_mm = 0.03;

  Eigen::Matrix3d turnAt(double c_deg) const {
    return Eigen::AngleAxisd(scale * radFromDeg(c_deg), u).toRotationMatrix();
  }
  /// base_T_sensor less the robot's position at C = c_deg (the header's (1)).
  Eigen::Isometry3d sensorAt(double c_deg) const {
    Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
    const Eigen::Matrix3d rot = turnAt(c_deg);
    x.linear() = rot * scene.base_R_tool * scene.tool_R_sensor;
    x.translation() = a + rot * (scene.base_R_tool * scene.tool_t_sensor_mm - a);
    return x;
  }
  Eigen::Vector3d tcpOffsetAt(double c_deg) const { return a - turnAt(c_deg) * a; }
};

AfterCCell cellOf(double tilt_deg, double radius_mm, double scale, int contacts = 4) {
  AfterCCell cell;
  cell.scene = goodCellScene(3, 60.0, contacts);
  cell.u = Eigen::AngleAxisd(radFromDeg(tilt_deg), Eigen::Vector3d(0.6, -0.8, 0.0)) * Eigen::Vector3d::UnitZ();
  Eigen::Vector3d off(0.8, 0.6, 0.0);
  off -= cell.u * cell.u.dot(off);
  cell.a = -off.normalized() * radius_mm;
  cell.scale = scale;
  return cell;
}

/// A capture plan: per capture its C angle and its robot position, keeping the sensor over the
/// board: at each angle the sensor's origin where it is at C = 0 at the reference, plus `moves`.
struct Stop {
  double c_deg = 0.0;
  Eigen::Vector3d move_mm = Eigen::Vector3d::Zero();
};

std::vector<Stop> defaultStops() {
  return {{0, {0, 0, 0}},     {0, {60, 0, 0}},    {0, {0, 60, 0}},  {90, {0, 0, 0}}, {90, {40, 30, 0}},
          {180, {0, 0, 0}},   {180, {-30, 40, 0}}, {270, {0, 0, 0}}};
}

struct Draw {
  SensorAfterCProblem problem;
  std::vector<Eigen::Vector3d> truth_markers;
};

/// One draw of `cell` at `stops`, the contacts at `contact_c_deg` (cycled) and the checks at
/// `check_c_deg` (cycled).
Draw drawOf(const AfterCCell& cell, const std::vector<Stop>& stops, std::uint32_t seed,
            const std::vector<double>& contact_c_deg = {0.0, 90.0, 200.0, 300.0},
            const std::vector<double>& check_c_deg = {35.0, 110.0, 250.0, 330.0}) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const auto noise = [&](double sigma) -> Eigen::Vector3d {
    return Eigen::Vector3d(n01(rng), n01(rng), n01(rng)) * sigma;
  };
  Draw draw;
  draw.truth_markers = markerBasePositions(cell.scene);
  HandEyeProblem& he = draw.problem.hand_eye;
  he.base_R_tool = cell.scene.base_R_tool;
  const Eigen::Vector3d reference = cell.scene.robot_mm.front();
  const Eigen::Vector3d sensor_origin = reference + cell.sensorAt(0.0).translation();
  for (std::size_t k = 0; k < stops.size(); ++k) {
    // The robot where the sensor's origin is back over the board, plus the move.
    const Eigen::Isometry3d offset = cell.sensorAt(stops[k].c_deg);
    const Eigen::Vector3d robot = sensor_origin - offset.translation() + stops[k].move_mm;
    const Eigen::Vector3d truly = robot + noise(cell.robot_sigma_mm);
    he.robot_mm.push_back(robot);
    draw.problem.capture_c_deg.push_back(stops[k].c_deg);
    Eigen::Isometry3d base_T_sensor = offset;
    base_T_sensor.translation() += truly;
    for (std::size_t m = 0; m < draw.truth_markers.size(); ++m) {
      const Eigen::Vector3d x = base_T_sensor.inverse() * draw.truth_markers[m];
      if (!(x.z() > 200.0 && std::abs(x.x()) < 0.45 * x.z() && std::abs(x.y()) < 0.35 * x.z())) continue;
      MarkerObservation o;
      o.capture = static_cast<int>(k);
      o.marker = static_cast<int>(m);
      o.sensor_mm = x + noise(cell.sensor_sigma_mm);
      he.observations.push_back(o);
    }
  }
  const double touch_sigma = std::hypot(cell.contact_sigma_mm, cell.robot_sigma_mm);
  const auto touch = [&](int marker, double c_deg) {
    return TouchedMarker{marker, draw.truth_markers[static_cast<std::size_t>(marker)] - cell.tcpOffsetAt(c_deg) +
                                     noise(touch_sigma)};
  };
  for (std::size_t c = 0; c < cell.scene.contact_markers.size() && !contact_c_deg.empty(); ++c) {
    const double c_deg = contact_c_deg[c % contact_c_deg.size()];
    he.contacts.push_back(touch(cell.scene.contact_markers[c], c_deg));
    draw.problem.contact_c_deg.push_back(c_deg);
  }
  for (std::size_t c = 0; c < cell.scene.check_markers.size() && !check_c_deg.empty(); ++c) {
    const double c_deg = check_c_deg[c % check_c_deg.size()];
    he.checks.push_back(touch(cell.scene.check_markers[c], c_deg));
    draw.problem.check_c_deg.push_back(c_deg);
  }
  return draw;
}

SensorAfterCOptions optionsOf(const AfterCCell& cell) {
  SensorAfterCOptions options;
  options.noise.sensor_sigma_mm = cell.sensor_sigma_mm;
  options.noise.robot_sigma_mm = cell.robot_sigma_mm;
  options.noise.contact_sigma_mm = cell.contact_sigma_mm;
  return options;
}

/// (theta, t)'s error against the truth, tool frame: theta of R_est R_true^T.
Eigen::Matrix<double, 6, 1> errorOf(const SensorAfterCResult& r, const AfterCCell& cell) {
  Eigen::Matrix<double, 6, 1> e;
  const Eigen::AngleAxisd aa(r.rotation * cell.scene.tool_R_sensor.transpose());
  e.head<3>() = aa.angle() * aa.axis();
  e.tail<3>() = r.translation_mm - cell.scene.tool_t_sensor_mm;
  return e;
}

std::string reasonOf(const SensorAfterCResult& r) { return afterCReasonName(r.reason); }

}  // namespace

TEST_CASE("sensor after C: the solve finds the sensor's pose, the axis and the encoder it was drawn from",
          "[calib][c_axis]") {
  const AfterCCell cell = cellOf(0.3, 22.0, 1.003);
  const Draw draw = drawOf(cell, defaultStops(), 11);
  const SensorAfterCResult r = solveSensorAfterC(draw.problem, optionsOf(cell));
  INFO(r.message);
  REQUIRE(r.ok());
  CHECK(r.translation_fixed);
  const Eigen::Matrix<double, 6, 1> e = errorOf(r, cell);
  REQUIRE(r.uncertainty);
  // Within 4 sigma per component (one draw).
  for (int i = 0; i < 6; ++i) CHECK(std::abs(e(i)) < 4.0 * std::sqrt(r.uncertainty->covariance(i, i)) + 1e-9);
  CHECK(e.tail<3>().norm() < 0.1);
  CHECK(degFromRad(e.head<3>().norm()) < 0.01);
  CHECK(std::acos(std::clamp(r.axis.direction_base.dot(cell.u), -1.0, 1.0)) * kDegPerRad <
        4.0 * r.axis.tilt_sigma_deg + 1e-6);
  CHECK(r.axis.tilt_deg == Approx(0.3).margin(4.0 * r.axis.tilt_sigma_deg));
  CHECK((r.axis.offset_mm - (-cell.a)).norm() < 4.0 * r.axis.offset_sigma_mm * std::sqrt(2.0));
  CHECK(r.axis.radius_mm == Approx(22.0).margin(0.1));
  CHECK(r.axis.encoder_scale == Approx(1.003).margin(4.0 * r.axis.encoder_scale_sigma));
  CHECK(r.axis.encoder_scale_sigma < 2e-4);
  // The encoder 0.3 % off: said.
  bool said = false;
  for (const Warning& w : r.warnings) said |= w.kind == WarningKind::c_encoder;
  CHECK(said);
  // Every angle's turn as seen, against the reading.
  REQUIRE(r.angles.size() == 4);
  for (const AngleRow& row : r.angles) CHECK(std::abs(row.residual_deg) < 0.02);
  CHECK(r.angles[2].seen_turn_deg == Approx(180.0 * 1.003).margin(0.02));
  // The checks at their own C angles pass with an honest expected error.
  REQUIRE(r.check_gate);
  CHECK(r.check_gate->pass());
  CHECK(r.check_mean_mm < 0.1);
  // The pose at an angle maps the sensor's points onto the markers.
  const Eigen::Isometry3d at = r.baseOffsetSensorAt(123.0);
  const Eigen::Isometry3d truth = cell.sensorAt(123.0);
  CHECK((at.translation() - truth.translation()).norm() < 0.1);
  CHECK(Eigen::AngleAxisd(at.linear() * truth.linear().transpose()).angle() < radFromDeg(0.01));
}

TEST_CASE("sensor after C: C counted the other way is found and said", "[calib][c_axis]") {
  const AfterCCell cell = cellOf(0.2, 15.0, -1.0);
  const Draw draw = drawOf(cell, defaultStops(), 12);
  const SensorAfterCResult r = solveSensorAfterC(draw.problem, optionsOf(cell));
  INFO(r.message);
  REQUIRE(r.ok());
  CHECK(r.axis.encoder_scale == Approx(-1.0).margin(1e-3));
  CHECK(errorOf(r, cell).tail<3>().norm() < 0.1);
  bool said = false;
  for (const Warning& w : r.warnings) {
    said |= w.kind == WarningKind::c_encoder && w.message.find("other way") != std::string::npos;
  }
  CHECK(said);
}

TEST_CASE("sensor after C: without a touch the translation along the axis is said unknown, never 0",
          "[calib][c_axis]") {
  const AfterCCell cell = cellOf(0.3, 22.0, 1.0);
  const Draw draw = drawOf(cell, defaultStops(), 13, {});
  REQUIRE(draw.problem.hand_eye.checks.size() == 16);
  const SensorAfterCResult r = solveSensorAfterC(draw.problem, optionsOf(cell));
  CHECK(r.status == Status::insufficient_data);
  CHECK(reasonOf(r) == "translation_unfixed");
  CHECK_FALSE(r.translation_fixed);
  // Nothing stated with a sigma that the data do not give: no uncertainty, no offset, no check.
  CHECK_FALSE(r.uncertainty.has_value());
  CHECK_FALSE(r.axis.ok());
  CHECK_FALSE(r.check_gate.has_value());
  CHECK_THAT(r.message, Contains("Touch one marker") && Contains("no translation is given"));
  CHECK_FALSE(r.translation_mm.allFinite());  // not a 0 that would read as a value
  CHECK_FALSE(r.axis.offset_mm.allFinite());
  // What the captures do give: the rotation, the tilt, the encoder, the sensor's radius about the axis.
  CHECK(degFromRad(errorOf(r, cell).head<3>().norm()) < 0.01);
  CHECK(r.axis.tilt_deg == Approx(0.3).margin(4.0 * r.axis.tilt_sigma_deg));
  CHECK(r.axis.encoder_scale == Approx(1.0).margin(4.0 * r.axis.encoder_scale_sigma));
  const Eigen::Vector3d v = cell.scene.base_R_tool * cell.scene.tool_t_sensor_mm - cell.a;
  const Eigen::Vector3d v_perp = v - cell.u * cell.u.dot(v);
  CHECK((r.sensor_offset_from_axis_mm - v_perp).norm() < 0.1);
  CHECK(r.checks.empty());  // 16 checks given, none judged
}

TEST_CASE("sensor after C: too few C angles, too close, or no moves at one angle are refused with what to do",
          "[calib][c_axis]") {
  const AfterCCell cell = cellOf(0.3, 22.0, 1.0);
  SECTION("one angle") {
    const std::vector<Stop> stops{{0, {0, 0, 0}}, {0, {60, 0, 0}}, {0, {0, 60, 0}}};
    const SensorAfterCResult r = solveSensorAfterC(drawOf(cell, stops, 1).problem, optionsOf(cell));
    CHECK(r.status == Status::insufficient_data);
    CHECK(reasonOf(r) == "too_few_angles");
    CHECK_THAT(r.message, Contains("at 1 distinct C angle:") && Contains("two of them 20 to 160 deg apart"));
  }
  SECTION("three angles 10 deg apart") {
    const std::vector<Stop> stops{{0, {0, 0, 0}}, {0, {60, 0, 0}}, {0, {0, 60, 0}}, {5, {0, 0, 0}}, {10, {0, 0, 0}}};
    const SensorAfterCResult r = solveSensorAfterC(drawOf(cell, stops, 2).problem, optionsOf(cell));
    CHECK(reasonOf(r) == "too_few_angles");
    CHECK_THAT(r.message, Contains("3 distinct C angles at most 10.0 deg apart"));
  }
  SECTION("two angles: a misread one would be the encoder's scale") {
    const std::vector<Stop> stops{{0, {0, 0, 0}}, {0, {60, 0, 0}}, {0, {0, 60, 0}}, {90, {0, 0, 0}}};
    const SensorAfterCResult r = solveSensorAfterC(drawOf(cell, stops, 2).problem, optionsOf(cell));
    CHECK(reasonOf(r) == "too_few_angles");
    CHECK_THAT(r.message, Contains("3 or more C angles"));
  }
  SECTION("half turns only: which way C counts is not told") {
    const std::vector<Stop> stops{{0, {0, 0, 0}}, {0, {60, 0, 0}}, {0, {0, 60, 0}}, {180, {0, 0, 0}}, {360, {0, 0, 0}}};
    const SensorAfterCResult r = solveSensorAfterC(drawOf(cell, stops, 2).problem, optionsOf(cell));
    CHECK(reasonOf(r) == "too_few_angles");
    CHECK_THAT(r.message, Contains("within 0.0 deg of a whole or a half turn") && Contains("20 to 160 deg apart"));
  }
  SECTION("no angle with two move directions") {
    const std::vector<Stop> stops{{0, {0, 0, 0}}, {0, {60, 0, 0}}, {90, {0, 0, 0}}, {90, {0, 60, 0}}, {180, {0, 0, 0}}};
    const Draw draw = drawOf(cell, stops, 3);
    const SensorAfterCResult r = solveSensorAfterC(draw.problem, optionsOf(cell));
    CHECK(r.status == Status::degenerate_motion);
    CHECK(reasonOf(r) == "no_rotation");
    CHECK_THAT(r.message, Contains("two non-parallel directions"));
    // What a grid board's numbering would refuse first, told from the positions (validate).
    const TurnedNumberingForecast f = forecastTurnedNumbering(draw.problem.capture_c_deg, draw.problem.hand_eye.robot_mm);
    CHECK(f.reason == TurnedNumberingReason::no_rotation);
    CHECK(f.rotation_angle == -1);
  }
  SECTION("sizes that do not match") {
    Draw draw = drawOf(cell, defaultStops(), 4);
    draw.problem.capture_c_deg.pop_back();
    const SensorAfterCResult r = solveSensorAfterC(draw.problem, optionsOf(cell));
    CHECK(r.status == Status::invalid_input);
  }
  SECTION("a value that is not a number, a marker observed twice") {
    Draw draw = drawOf(cell, defaultStops(), 4);
    SensorAfterCProblem nan = draw.problem;
    nan.capture_c_deg[3] = std::nan("");
    const SensorAfterCResult r1 = solveSensorAfterC(nan, optionsOf(cell));
    CHECK(r1.status == Status::invalid_input);
    CHECK_THAT(r1.message, Contains("capture 3"));
    SensorAfterCProblem twice = draw.problem;
    twice.hand_eye.observations.push_back(twice.hand_eye.observations.front());
    const SensorAfterCResult r2 = solveSensorAfterC(twice, optionsOf(cell));
    CHECK(r2.status == Status::invalid_input);
    CHECK_THAT(r2.message, Contains("observed twice"));
  }
}

TEST_CASE("sensor after C: a sensor that does not turn with C is told to be before C", "[calib][c_axis]") {
  AfterCCell cell = cellOf(0.3, 22.0, 1.0);
  cell.scale = 0.0;  // nothing the sensor sees turns: it sits on the Z carriage
  const SensorAfterCResult r = solveSensorAfterC(drawOf(cell, defaultStops(), 5).problem, optionsOf(cell));
  CHECK(r.status == Status::inconsistent_moves);
  CHECK(reasonOf(r) == "sensor_not_turning");
  CHECK_THAT(r.message, Contains("sensor: before_c"));
}

namespace {

/// `draw` as a controller that counts base axis `axis` the other way records it: that component
/// of every robot position, contact and check negated (the C readings as the encoder gave them).
Draw mirroredAlong(Draw draw, int axis) {
  HandEyeProblem& he = draw.problem.hand_eye;
  for (Eigen::Vector3d& p : he.robot_mm) p(axis) = -p(axis);
  for (TouchedMarker& t : he.contacts) t.base_mm(axis) = -t.base_mm(axis);
  for (TouchedMarker& t : he.checks) t.base_mm(axis) = -t.base_mm(axis);
  return draw;
}

}  // namespace

TEST_CASE("sensor after C: a robot frame mirrored against the sensor's is refused, from the moves or the head's side",
          "[calib][c_axis]") {
  const AfterCCell cell = cellOf(0.3, 22.0, 1.0);
  SECTION("the truth: the head on the sensor's side at every capture, the moves in one plane cannot show it") {
    const SensorAfterCResult r = solveSensorAfterC(drawOf(cell, defaultStops(), 31).problem, optionsOf(cell));
    INFO(r.message);
    REQUIRE(r.ok());
    CHECK(r.head_side.checked);
    CHECK(r.head_side.ok);
    CHECK(r.head_side.sensor_looks_down);
    CHECK(r.head_side.tcp_mm > 100.0);  // the TCP above the board, as the head touches it
    CHECK(r.head_side.decisive);
    CHECK_FALSE(r.handedness_from_moves);
    for (const Warning& w : r.warnings) CHECK(w.kind != WarningKind::handedness_unverified);
  }
  SECTION("moves in one plane, Z counted downwards: the TCP behind the board") {
    const SensorAfterCResult r =
        solveSensorAfterC(mirroredAlong(drawOf(cell, defaultStops(), 32), 2).problem, optionsOf(cell));
    CHECK(r.status == Status::mirrored_frame);
    CHECK(reasonOf(r) == "mirrored_frame");
    CHECK_THAT(r.message, Contains("behind the board") && Contains("Z axis counts downwards") &&
                              Contains("robot_axes: [x, y, -z]"));
    CHECK(r.head_side.checked);
    CHECK_FALSE(r.head_side.ok);
    CHECK(r.head_side.tcp_mm < -100.0);
    REQUIRE(r.concerns.captures.size() == 1);
    CHECK_FALSE(r.axis.ok());  // fitted in a mirrored frame: not to be used
    CHECK_FALSE(r.uncertainty.has_value());
  }
  SECTION("moves in one plane, Y counted the other way: the sensor looking up, the turns reversed") {
    const SensorAfterCResult r =
        solveSensorAfterC(mirroredAlong(drawOf(cell, defaultStops(), 33), 1).problem, optionsOf(cell));
    CHECK(r.status == Status::mirrored_frame);
    CHECK_THAT(r.message, Contains("X or Y axis counts the other way") && Contains("counted the other way (encoder"));
    CHECK(r.head_side.sensor_looks_up);
  }
  SECTION("moves in 3 directions at one C angle: the moves themselves are a mirror image") {
    std::vector<Stop> stops = defaultStops();
    stops.insert(stops.begin() + 3, Stop{0.0, {0, 0, 40}});
    const SensorAfterCResult truth = solveSensorAfterC(drawOf(cell, stops, 34).problem, optionsOf(cell));
    INFO(truth.message);
    REQUIRE(truth.ok());
    CHECK(truth.handedness_from_moves);
    CHECK(truth.head_side.ok);
    const SensorAfterCResult r = solveSensorAfterC(mirroredAlong(drawOf(cell, stops, 34), 2).problem, optionsOf(cell));
    CHECK(r.status == Status::mirrored_frame);
    CHECK_THAT(r.message, Contains("at C = 0.00 deg the robot's moves are a mirror image") && Contains("robot_axes"));
    CHECK(r.concerns.captures == std::vector<int>{0, 1, 2, 3});
  }
  SECTION("one capture alone out of the others' plane at C = 0 with its Z move reversed: it is named with the mirror") {
    std::vector<Stop> stops = defaultStops();
    stops.insert(stops.begin() + 3, {Stop{0.0, {40, 40, 0}}, Stop{0.0, {0, 0, 30}}});
    Draw draw = drawOf(cell, stops, 36);
    const SensorAfterCResult truth = solveSensorAfterC(draw.problem, optionsOf(cell));
    INFO(truth.message);
    REQUIRE(truth.ok());
    CHECK(truth.handedness_from_moves);
    draw.problem.hand_eye.robot_mm[4].z() -= 60.0;  // recorded 30 mm below where it was
    const SensorAfterCResult r = solveSensorAfterC(draw.problem, optionsOf(cell));
    CHECK(r.status == Status::mirrored_frame);
    CHECK_THAT(r.message, Contains("or else the robot position of capture 4 is off: it is the only capture out of "
                                   "the others' plane"));
  }
  SECTION("the TCP at the board's height when capturing: the head's side cannot tell, said, for the truth and its "
          "mirror alike") {
    AfterCCell near = cell;
    const double drop = near.scene.robot_mm.front().z() - 4.0 - 8.0;
    near.scene.tool_t_sensor_mm.z() += drop;
    for (Eigen::Vector3d& p : near.scene.robot_mm) p.z() -= drop;
    for (const int axis : {-1, 2}) {
      const Draw draw = drawOf(near, defaultStops(), 37);
      const SensorAfterCResult r =
          solveSensorAfterC(axis < 0 ? draw.problem : mirroredAlong(draw, axis).problem, optionsOf(near));
      INFO(axis << ": " << r.message);
      REQUIRE(r.ok());
      CHECK(r.head_side.ok);
      CHECK_FALSE(r.head_side.decisive);
      CHECK(std::abs(r.head_side.near_tcp_mm) < 15.0);
      bool said = false;
      for (const Warning& w : r.warnings) {
        said |= w.kind == WarningKind::handedness_unverified &&
                w.message.find("within the margin of the board's plane at every capture") != std::string::npos;
      }
      CHECK(said);
    }
  }
  SECTION("without a touch the head's side is not checked, the translation not given") {
    const SensorAfterCResult r =
        solveSensorAfterC(mirroredAlong(drawOf(cell, defaultStops(), 35, {}), 2).problem, optionsOf(cell));
    CHECK(reasonOf(r) == "translation_unfixed");
    CHECK_FALSE(r.head_side.checked);
  }
}

TEST_CASE("sensor after C: a sensor whose points shear with depth is named from the moves in 3 directions at one angle",
          "[calib][c_axis]") {
  const AfterCCell cell = cellOf(0.3, 22.0, 1.0);
  std::vector<Stop> stops = defaultStops();
  stops.insert(stops.begin() + 3, {Stop{0.0, {40, 40, 0}}, Stop{0.0, {0, 0, 40}}, Stop{0.0, {30, 30, 80}}});
  const Draw rigid = drawOf(cell, stops, 38);
  const SensorAfterCResult truth = solveSensorAfterC(rigid.problem, optionsOf(cell));
  INFO(truth.message);
  REQUIRE(truth.ok());
  CHECK(truth.handedness_from_moves);
  CHECK_FALSE(truth.depth_shear.has_value());
  // x' = x + k z, as a depth map back-projected with its principal point 10 px off at fx 530.
  for (const double k : {0.019, -0.038}) {
    Draw sheared = rigid;
    for (MarkerObservation& o : sheared.problem.hand_eye.observations) o.sensor_mm.x() += k * o.sensor_mm.z();
    const SensorAfterCResult r = solveSensorAfterC(sheared.problem, optionsOf(cell));
    INFO(k << ": " << r.message);
    CHECK(r.status == Status::inconsistent_moves);
    CHECK(reasonOf(r) == "depth_shear");
    REQUIRE(r.depth_shear.has_value());
    CHECK(r.depth_shear->x() == Approx(k).margin(0.003));
    CHECK(std::abs(r.depth_shear->y()) < 0.003);
    CHECK_THAT(r.message, Contains("at C = 0.00 deg") && Contains("the sensor's points shear with depth") &&
                              Contains("principal point off"));
    CHECK(r.concerns.captures.empty());  // no capture is to blame
  }
  CHECK(truth.depth_shear_tested);
  // 4 captures in 3 directions at C = 0 (a shear there cannot be told from one position off), 5 at
  // C = 90: the angle that tells it is the one heard, and nothing is counted as tested.
  std::vector<Stop> two = {{0, {0, 0, 0}},    {0, {60, 0, 0}},     {0, {0, 60, 0}},      {0, {0, 0, 40}},
                           {90, {0, 0, 0}},   {90, {40, 30, 0}},   {90, {-30, 40, 0}},   {90, {0, 0, 40}},
                           {90, {20, 20, 80}}, {180, {0, 0, 0}},   {180, {-30, 40, 0}},  {270, {0, 0, 0}}};
  const Draw both = drawOf(cell, two, 39);
  const SensorAfterCResult clean = solveSensorAfterC(both.problem, optionsOf(cell));
  INFO(clean.message);
  REQUIRE(clean.ok());
  CHECK(clean.depth_shear_tested);
  Draw sheared = both;
  for (MarkerObservation& o : sheared.problem.hand_eye.observations) o.sensor_mm.x() += 0.019 * o.sensor_mm.z();
  const SensorAfterCResult r = solveSensorAfterC(sheared.problem, optionsOf(cell));
  INFO(r.message);
  CHECK_FALSE(r.depth_shear_tested);
  REQUIRE(r.depth_shear.has_value());
  CHECK(r.depth_shear->x() == Approx(0.019).margin(0.004));
  bool warned = false;
  for (const Warning& w : r.warnings) warned |= w.kind == WarningKind::depth_shear;
  CHECK((reasonOf(r) == "depth_shear" || (r.ok() && warned)));
  if (!r.ok()) CHECK_THAT(r.message, Contains("at C = 90.00 deg"));
}

TEST_CASE("sensor after C: a robot without recording noise, and contacts noisier than their prior", "[calib][c_axis]") {
  SECTION("robot_sigma_mm 0: the captures' robot positions are held") {
    AfterCCell cell = cellOf(0.3, 22.0, 1.0);
    cell.robot_sigma_mm = 0.0;
    const SensorAfterCResult r = solveSensorAfterC(drawOf(cell, defaultStops(), 31).problem, optionsOf(cell));
    INFO(r.message);
    REQUIRE(r.ok());
    CHECK(errorOf(r, cell).tail<3>().norm() < 0.1);
    for (const Eigen::Vector3d& d : r.robot_correction_mm) CHECK(d.norm() == 0.0);
  }
  SECTION("10 contacts scattering 2x their prior, one draw: taken as that noisy, said") {
    AfterCCell cell = cellOf(0.3, 22.0, 1.0, 10);
    cell.contact_sigma_mm = 0.06;
    SensorAfterCOptions options = optionsOf(cell);
    options.noise.contact_sigma_mm = 0.03;
    const SensorAfterCResult r = solveSensorAfterC(drawOf(cell, defaultStops(), 40).problem, options);
    INFO(r.message);
    REQUIRE(r.ok());
    CHECK(r.touch_noise_factor > 1.3);
    CHECK(r.noise.contact.used_mm == Approx(0.03 * r.touch_noise_factor));
  }
}

// The rates below (10 draws each) are statistics: the sanitizer pass leaves them out (scripts/test),
// the single draws above run there.
TEST_CASE("sensor after C rates: 10 contacts scattering 2x their prior are taken as that noisy, said",
          "[calib][c_axis]") {
  AfterCCell cell = cellOf(0.3, 22.0, 1.0, 10);
  cell.contact_sigma_mm = 0.06;
  SensorAfterCOptions options = optionsOf(cell);
  options.noise.contact_sigma_mm = 0.03;
  int widened = 0, said = 0, ok = 0;
  for (std::uint32_t seed = 40; seed < 50; ++seed) {
    const SensorAfterCResult r = solveSensorAfterC(drawOf(cell, defaultStops(), seed).problem, options);
    if (!r.ok()) continue;
    ++ok;
    widened += r.touch_noise_factor > 1.3 ? 1 : 0;
    for (const Warning& w : r.warnings) said += w.kind == WarningKind::contacts_scatter ? 1 : 0;
    CHECK(r.noise.contact.used_mm == Approx(0.03 * r.touch_noise_factor));
  }
  CHECK(ok == 10);
  CHECK(widened >= 8);
  CHECK(said >= 5);
}

TEST_CASE("sensor after C: a capture whose robot position is recorded 0.5 mm off is named", "[calib][c_axis]") {
  const AfterCCell cell = cellOf(0.3, 22.0, 1.0);
  Draw draw = drawOf(cell, defaultStops(), 24);
  draw.problem.hand_eye.robot_mm[6] += Eigen::Vector3d(0.0, 0.5, 0.0);
  const SensorAfterCResult r = solveSensorAfterC(draw.problem, optionsOf(cell));
  CHECK(reasonOf(r) == "capture_disagrees");
  CHECK(r.concerns.captures == std::vector<int>{6});
  CHECK_THAT(r.message, Contains("capture 6 (C 180.00 deg") && Contains("Check its C angle and its robot position"));
}

TEST_CASE("sensor after C: a capture recorded at the wrong C angle is named", "[calib][c_axis]") {
  const AfterCCell cell = cellOf(0.3, 22.0, 1.0);
  Draw draw = drawOf(cell, defaultStops(), 21);
  draw.problem.capture_c_deg[4] = 93.0;  // taken at 90
  SensorAfterCOptions options = optionsOf(cell);
  options.naming.capture = [](int k) { return "captures[" + std::to_string(k) + "]"; };
  const SensorAfterCResult r = solveSensorAfterC(draw.problem, options);
  CHECK(r.status == Status::inconsistent_moves);
  CHECK(reasonOf(r) == "capture_disagrees");
  CHECK_THAT(r.message, Contains("captures[4] (C 93.00 deg, robot [") && Contains("Check its C angle"));
  CHECK(r.concerns.captures == std::vector<int>{4});
}

TEST_CASE("sensor after C: a contact touched at the wrong marker is named", "[calib][c_axis]") {
  AfterCCell cell = cellOf(0.3, 22.0, 1.0);
  Draw draw = drawOf(cell, defaultStops(), 22);
  draw.problem.hand_eye.contacts[2].base_mm += Eigen::Vector3d(15.0, 0.0, 0.0);  // the marker next to it
  const SensorAfterCResult r = solveSensorAfterC(draw.problem, optionsOf(cell));
  CHECK(r.status == Status::no_contact_consensus);
  CHECK(reasonOf(r) == "contacts_disagree");
  CHECK(r.concerns.contacts == std::vector<int>{2});
}

TEST_CASE("sensor after C: a check at the wrong marker fails the checks' gate", "[calib][c_axis]") {
  const AfterCCell cell = cellOf(0.3, 22.0, 1.0);
  Draw draw = drawOf(cell, defaultStops(), 23);
  draw.problem.hand_eye.checks[5].base_mm += Eigen::Vector3d(0.0, 15.0, 0.0);
  const SensorAfterCResult r = solveSensorAfterC(draw.problem, optionsOf(cell));
  CHECK(r.status == Status::checks_disagree);
  REQUIRE(r.check_gate);
  CHECK(r.check_gate->off == std::vector<int>{5});
}

TEST_CASE("sensor after C accuracy: over many draws the 1 sigma covers the error, within 1.25x an oracle",
          "[calib][c_axis][accuracy]") {
  // 80 draws of cells with random tilts, offsets and encoder scales; per draw the Mahalanobis
  // distance of (theta, t) and of the axis (tilt, a, s), and held-out touches at random C angles:
  // the TCP's predicted position (the marker the sensor puts there, the axis's offset) against
  // the oracle handed the true marker position (the axis still fitted, from the same touches).
  std::mt19937 rng(2029);
  std::uniform_real_distribution<double> tilt(0.0, 0.5), radius(5.0, 40.0), scale(0.995, 1.005),
      angle(0.0, 360.0);
  const int draws = 80;
  std::normal_distribution<double> touch_noise(0.0, std::hypot(0.03, 0.01));
  double exact_sq = 0.0, exact_oracle_sq = 0.0;
  double pose_m2 = 0.0, axis_m2 = 0.0, held_sq = 0.0, oracle_sq = 0.0, t_sq = 0.0, rot_sq = 0.0, tilt_sq = 0.0,
         scale_sq = 0.0, tilt_sigma_sum = 0.0;
  int ok = 0, held = 0;
  for (int d = 0; d < draws; ++d) {
    const AfterCCell cell = cellOf(tilt(rng), radius(rng), scale(rng));
    const Draw draw = drawOf(cell, defaultStops(), 5000 + static_cast<std::uint32_t>(d), {0.0, 90.0, 200.0, 300.0}, {});
    const SensorAfterCResult r = solveSensorAfterC(draw.problem, optionsOf(cell));
    if (!r.ok()) continue;
    ++ok;
    const Eigen::Matrix<double, 6, 1> e = errorOf(r, cell);
    pose_m2 += e.dot(r.uncertainty->covariance.ldlt().solve(e)) / 6.0;
    rot_sq += e.head<3>().squaredNorm();
    t_sq += e.tail<3>().squaredNorm();
    Eigen::Matrix<double, 5, 1> ea;
    const Eigen::Vector2d tilt_true = [&] {
      const Eigen::Vector3d n = Eigen::Vector3d::UnitZ().cross(cell.u);
      return n.norm() > 0 ? Eigen::Vector2d((n.normalized() * std::atan2(n.norm(), cell.u.z())).head<2>())
                          : Eigen::Vector2d::Zero();
    }();
    const Eigen::Vector3d n = Eigen::Vector3d::UnitZ().cross(r.axis.direction_base);
    const Eigen::Vector2d tilt_est =
        n.norm() > 0 ? Eigen::Vector2d((n.normalized() * std::atan2(n.norm(), r.axis.direction_base.z())).head<2>())
                     : Eigen::Vector2d::Zero();
    // a along the estimate's plane basis (exp([tilt]x) e_x, e_y).
    const Eigen::Vector3d w(tilt_est.x(), tilt_est.y(), 0.0);
    const Eigen::Matrix3d basis = w.norm() > 0 ? Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix()
                                               : Eigen::Matrix3d::Identity();
    const Eigen::Vector3d a_est = -r.axis.offset_mm;
    ea << tilt_est - tilt_true, basis.col(0).dot(a_est - cell.a), basis.col(1).dot(a_est - cell.a),
        r.axis.encoder_scale - cell.scale;
    axis_m2 += ea.dot(r.axis.covariance.ldlt().solve(ea)) / 5.0;
    tilt_sq += std::pow(std::acos(std::clamp(r.axis.direction_base.dot(cell.u), -1.0, 1.0)) * kDegPerRad, 2);
    tilt_sigma_sum += r.axis.tilt_sigma_deg;
    scale_sq += std::pow(r.axis.encoder_scale - cell.scale, 2);
    // Held-out touches: the 16 check markers, each at 2 random angles.
    for (int h = 0; h < 32; ++h) {
      const int marker = cell.scene.check_markers[static_cast<std::size_t>(h % 16)];
      const double c = angle(rng);
      const Eigen::Vector3d tcp_true = draw.truth_markers[static_cast<std::size_t>(marker)];
      const Eigen::Vector3d exact = tcp_true - cell.tcpOffsetAt(c);  // where a perfect touch stood
      // A touch as the contacts are made: its noise (0.03 mm) and the robot's (0.01 mm).
      const Eigen::Vector3d robot =
          exact + Eigen::Vector3d(touch_noise(rng), touch_noise(rng), touch_noise(rng));
      const auto it = std::find(r.markers.begin(), r.markers.end(), marker);
      if (it == r.markers.end()) continue;
      const Eigen::Vector3d predicted = r.marker_base_mm[static_cast<std::size_t>(it - r.markers.begin())];
      held_sq += (predicted - (robot + r.axis.tcpOffsetAt(c))).squaredNorm();
      oracle_sq += (tcp_true - (robot + r.axis.tcpOffsetAt(c))).squaredNorm();
      exact_sq += (predicted - (exact + r.axis.tcpOffsetAt(c))).squaredNorm();
      exact_oracle_sq += (tcp_true - (exact + r.axis.tcpOffsetAt(c))).squaredNorm();
      ++held;
    }
  }
  const double pose_rms = std::sqrt(pose_m2 / ok), axis_rms = std::sqrt(axis_m2 / ok);
  const double held_rms = std::sqrt(held_sq / held), oracle_rms = std::sqrt(oracle_sq / held);
  const double exact_rms = std::sqrt(exact_sq / held), exact_oracle_rms = std::sqrt(exact_oracle_sq / held);
  if (std::getenv("GANTRYCAL_PRINT_FIGURES")) {
    std::printf("sensor after C, %d of %d draws ok: RMS error rotation %.5f deg, translation %.4f mm, tilt %.5f deg "
                "(mean 1 sigma %.5f), encoder scale %.6f; Mahalanobis per dof (theta, t) %.3f, axis %.3f; held-out "
                "touches %.4f mm RMS, oracle %.4f mm (ratio %.3f); against the true TCP positions %.4f mm, oracle "
                "%.4f mm (ratio %.3f)\n",
                ok, draws, degFromRad(std::sqrt(rot_sq / ok)), std::sqrt(t_sq / ok), std::sqrt(tilt_sq / ok),
                tilt_sigma_sum / ok, std::sqrt(scale_sq / ok), pose_rms, axis_rms, held_rms, oracle_rms,
                held_rms / oracle_rms, exact_rms, exact_oracle_rms, exact_rms / exact_oracle_rms);
  }
  CHECK(ok >= draws - 2);
  CHECK(pose_rms > 0.8);
  CHECK(pose_rms < 1.25);
  CHECK(axis_rms > 0.8);
  CHECK(axis_rms < 1.25);
  CHECK(held_rms / oracle_rms < 1.25);
  CHECK(exact_rms / exact_oracle_rms < 1.4);  // the marker's own 3 unknowns: what the oracle is handed
}

TEST_CASE("sensor after C accuracy: a point the sensor sees at a C angle is located within the 1 sigma of "
          "TurningSensor's joint covariance", "[calib][c_axis][accuracy]") {
  // 40 draws of random cells (as above); per draw the check markers as the sensor sees them
  // (noise-free) at random C angles, located in base (TurningSensor::locate) and the controller's
  // position for the TCP on them at another random angle: their errors against the truth over
  // locateCovariance, RMS Mahalanobis per dof. The turned point's errors and the axis's are
  // correlated (the touch fixes both): summing them as independent would overstate the sigma up
  // to sqrt(5) times at C = 180.
  std::mt19937 rng(4029);
  std::uniform_real_distribution<double> tilt(0.0, 0.5), radius(5.0, 40.0), scale(0.995, 1.005),
      angle(0.0, 360.0);
  double seen_m2 = 0.0, reach_m2 = 0.0, independent_m2 = 0.0;
  int points = 0;
  for (int d = 0; d < 40; ++d) {
    const AfterCCell cell = cellOf(tilt(rng), radius(rng), scale(rng));
    const Draw draw = drawOf(cell, defaultStops(), 7000 + static_cast<std::uint32_t>(d), {0.0, 90.0, 200.0, 300.0}, {});
    const SensorAfterCResult r = solveSensorAfterC(draw.problem, optionsOf(cell));
    if (!r.ok()) continue;
    const TurningSensor sensor = r.turningSensor();
    const Eigen::Vector3d robot = draw.problem.hand_eye.robot_mm.front();
    for (int h = 0; h < 8; ++h) {
      const int marker = cell.scene.check_markers[static_cast<std::size_t>(h)];
      const Eigen::Vector3d q = draw.truth_markers[static_cast<std::size_t>(marker)];
      const double seen = angle(rng), reach = angle(rng);
      const Eigen::Vector3d x = cell.sensorAt(seen).inverse() * (q - robot);
      const Eigen::Vector3d e_seen = robot + sensor.locate(x, seen) - q;
      const Eigen::Matrix3d c_seen = sensor.locateCovariance(x, seen);
      seen_m2 += e_seen.dot(c_seen.ldlt().solve(e_seen)) / 3.0;
      const Eigen::Vector3d e_reach = robot + sensor.locate(x, seen, reach) - (q - cell.tcpOffsetAt(reach));
      reach_m2 += e_reach.dot(sensor.locateCovariance(x, seen, reach).ldlt().solve(e_reach)) / 3.0;
      // The same with the pose's and the axis's errors summed as independent (what it must not be).
      const Eigen::Matrix3d turn = r.axis.turnAt(seen);
      const Eigen::Vector3d w = r.base_R_tool * (r.rotation * x + r.translation_mm);
      const Eigen::Matrix3d pose = pointCovariance(r.rotation * x, r.uncertainty->translation_mm,
                                                   radFromDeg(r.uncertainty->rotation_deg));
      const Eigen::Matrix3d independent =
          turn * r.base_R_tool * pose * r.base_R_tool.transpose() * turn.transpose() + r.axis.carriedCovariance(w, seen);
      independent_m2 += e_seen.dot(independent.ldlt().solve(e_seen)) / 3.0;
      ++points;
    }
  }
  const double seen_rms = std::sqrt(seen_m2 / points), reach_rms = std::sqrt(reach_m2 / points),
               independent_rms = std::sqrt(independent_m2 / points);
  if (std::getenv("GANTRYCAL_PRINT_FIGURES")) {
    std::printf("sensor after C, %d located points: RMS Mahalanobis per dof %.3f (seen), %.3f (the TCP on it at "
                "another angle); summed as independent %.3f\n",
                points, seen_rms, reach_rms, independent_rms);
  }
  REQUIRE(points >= 300);
  CHECK(seen_rms > 0.75);
  CHECK(seen_rms < 1.33);
  CHECK(reach_rms > 0.75);
  CHECK(reach_rms < 1.33);
  CHECK(independent_rms < 0.75);  // overstated: why calibration.yaml carries the joint covariance
}

TEST_CASE("sensor after C accuracy: a sensor noisier than its prior is measured, the 1 sigma still covering the "
          "error",
          "[calib][c_axis][accuracy]") {
  AfterCCell cell = cellOf(0.3, 22.0, 1.0);
  cell.sensor_sigma_mm = 0.04;  // the prior stays 0.01
  SensorAfterCOptions options = optionsOf(cell);
  options.noise.sensor_sigma_mm = 0.01;
  double m2 = 0.0;
  int ok = 0;
  for (std::uint32_t d = 0; d < 40; ++d) {
    const SensorAfterCResult r = solveSensorAfterC(drawOf(cell, defaultStops(), 7000 + d).problem, options);
    INFO(r.message);
    CHECK(r.ok());
    if (!r.ok()) continue;
    ++ok;
    CHECK(r.noise.sensor.used_mm == Approx(0.04).epsilon(0.15));
    const Eigen::Matrix<double, 6, 1> e = errorOf(r, cell);
    m2 += e.dot(r.uncertainty->covariance.ldlt().solve(e)) / 6.0;
  }
  CHECK(ok == 40);
  const double rms = std::sqrt(m2 / ok);
  if (std::getenv("GANTRYCAL_PRINT_FIGURES")) {
    std::printf("sensor after C, sensor 4x its prior: Mahalanobis per dof %.3f\n", rms);
  }
  CHECK(rms < 1.25);
  CHECK(rms > 0.7);
}

TEST_CASE("sensor after C rates: a robot position 0.2 mm off (20 sigma) is named by leaving it out", "[calib][c_axis]") {
  // In the whole fit the axis's parameters take up part of one capture's offset; left out, the
  // others put its markers where they are, 0.2 mm from where its robot says (0.1 mm: 8 of 10).
  const AfterCCell cell = cellOf(0.3, 22.0, 1.0);
  int named = 0;
  for (std::uint32_t seed = 60; seed < 70; ++seed) {
    Draw draw = drawOf(cell, defaultStops(), seed);
    draw.problem.hand_eye.robot_mm[6] += Eigen::Vector3d(0.0, 0.2, 0.0);
    const SensorAfterCResult r = solveSensorAfterC(draw.problem, optionsOf(cell));
    named += reasonOf(r) == "capture_disagrees" && r.concerns.captures == std::vector<int>{6} ? 1 : 0;
  }
  CHECK(named == 10);
}

TEST_CASE("sensor after C rates: one contact 0.3 mm off among six is named by leaving it out", "[calib][c_axis]") {
  // Six contacts (15 dof): scatter alone would be taken as noise up to 3x; one that stands out
  // against the others is named instead.
  const AfterCCell cell = cellOf(0.3, 22.0, 1.0, 6);
  int named = 0;
  for (std::uint32_t seed = 80; seed < 90; ++seed) {
    Draw draw = drawOf(cell, defaultStops(), seed);
    draw.problem.hand_eye.contacts[3].base_mm += Eigen::Vector3d(0.3, 0.0, 0.0);
    const SensorAfterCResult r = solveSensorAfterC(draw.problem, optionsOf(cell));
    named += reasonOf(r) == "contacts_disagree" && r.concerns.contacts == std::vector<int>{3} &&
                     r.message.find("left out, they put its marker") != std::string::npos
                 ? 1
                 : 0;
  }
  CHECK(named >= 9);
}

// ------------------------------------------------------------------ a grid seen turned (turned_numbering.h)

namespace {

Board gridOf(const AfterCCell& cell) {
  Board board;
  board.pattern = Pattern::chessboard;
  board.rows = cell.scene.rows;
  board.cols = cell.scene.cols;
  board.spacing_mm = cell.scene.spacing_mm;
  return board;
}

/// `problem` as the images would number it: capture k's ids turned by seen_quarters[k] (1).
SensorAfterCProblem numberedAsSeen(SensorAfterCProblem problem, const Board& board, const std::vector<int>& seen_quarters) {
  return renumbered(problem, board, seen_quarters);
}

/// `draw`'s problem numbered as the images would (`seen`, as numberedAsSeen), resolved: it must
/// resolve, every capture renumbered back to the truth (quarters[k] undoing seen[k]).
TurnedNumbering resolvedAsSeen(const AfterCCell& cell, const Draw& draw, const Board& board,
                               const std::vector<int>& seen) {
  TurnedNumberingOptions options;
  options.sensor_sigma_mm = cell.sensor_sigma_mm;
  TurnedNumbering t = resolveTurnedNumbering(numberedAsSeen(draw.problem, board, seen), board, options);
  INFO(t.message);
  REQUIRE(t.ok());
  REQUIRE(t.quarters.size() == seen.size());
  for (std::size_t k = 0; k < seen.size(); ++k) CHECK(t.quarters[k] == (4 - seen[k]) % 4);
  return t;
}

/// Every stop of defaultStops with a move at every angle (270 gains one).
std::vector<Stop> movedAtEveryAngle() {
  std::vector<Stop> stops = defaultStops();
  stops.push_back({270, {30, -40, 0}});
  return stops;
}

}  // namespace

TEST_CASE("turned numbering: the board's turns onto itself as id maps", "[calib][c_axis]") {
  Board grid;
  grid.pattern = Pattern::chessboard;
  grid.rows = 7;
  grid.cols = 9;
  grid.spacing_mm = 15.0;
  CHECK(boardQuarterTurns(grid) == std::vector<int>{0, 2});
  const std::vector<int> half = turnedIds(grid, 2);
  CHECK(half[0] == 62);                         // [0, 0] -> [6, 8]
  CHECK(half[static_cast<std::size_t>(1 * 9 + 2)] == 5 * 9 + 6);  // [1, 2] -> [5, 6]
  for (int i = 0; i < 63; ++i) CHECK(half[static_cast<std::size_t>(half[static_cast<std::size_t>(i)])] == i);
  // The half turn is a turn: every marker's board position turned by 180 deg about the centre.
  const Eigen::Vector2d centre = 0.5 * (grid.position(0) + grid.position(62));
  for (int i = 0; i < 63; ++i) {
    CHECK((grid.position(half[static_cast<std::size_t>(i)]) - centre + (grid.position(i) - centre)).norm() < 1e-9);
  }
  Board square = grid;
  square.cols = 7;
  CHECK(boardQuarterTurns(square) == std::vector<int>{0, 1, 2, 3});
  const std::vector<int> q1 = turnedIds(square, 1), q2 = turnedIds(square, 2), q3 = turnedIds(square, 3);
  const Eigen::Vector2d mid = 0.5 * (square.position(0) + square.position(48));
  for (int i = 0; i < 49; ++i) {
    const auto u = static_cast<std::size_t>(i);
    CHECK(q1[static_cast<std::size_t>(q1[u])] == q2[u]);  // T T = T^2
    CHECK(q1[static_cast<std::size_t>(q2[u])] == q3[u]);
    CHECK(q1[static_cast<std::size_t>(q3[u])] == i);      // T^4 = 1
    // T turns the board by +90 deg (x along the columns, y along the rows).
    const Eigen::Vector2d p = square.position(i) - mid, t = square.position(q1[u]) - mid;
    CHECK((t - Eigen::Vector2d(-p.y(), p.x())).norm() < 1e-9);
  }
  Board charuco = Board::charuco(8, 6, 20.0, 15.0, "DICT_5X5_100");
  CHECK(boardQuarterTurns(charuco) == std::vector<int>{0});
  Board asymmetric = grid;
  asymmetric.pattern = Pattern::asymmetric_circles;
  CHECK(boardQuarterTurns(asymmetric) == std::vector<int>{0});
}

TEST_CASE("turned numbering: each capture's numbering is told from the moves at its C angle", "[calib][c_axis]") {
  const AfterCCell cell = cellOf(0.3, 22.0, 1.0);
  const Board board = gridOf(cell);
  const Draw draw = drawOf(cell, movedAtEveryAngle(), 21);
  // As the images number them: the reference as it is, the turned views half a turn off or not,
  // one capture at an angle off its angle's first.
  const std::vector<int> seen = {0, 2, 0, 2, 2, 0, 2, 2, 2};
  const SensorAfterCProblem as_seen = numberedAsSeen(draw.problem, board, seen);
  const TurnedNumbering t = resolvedAsSeen(cell, draw, board, seen);
  CHECK(t.reference_capture == 0);
  CHECK(t.rotation_angle == 0);
  REQUIRE(t.angles.size() == 4);
  for (const TurnedAngle& a : t.angles) {
    CHECK(a.resolved);
    if (a.c_deg == 0.0) continue;  // the reference's angle
    CHECK(a.misfit_deg < 2.0);
    CHECK(a.next_misfit_deg > 170.0);
    CHECK(std::abs(std::remainder(a.turn_deg - a.c_deg, 360.0)) < 1.0);
  }
  // Renumbered, the problem is the truth's again, and the after-C solve finds the truth.
  const SensorAfterCProblem fixed = renumbered(as_seen, board, t.quarters);
  REQUIRE(fixed.hand_eye.observations.size() == draw.problem.hand_eye.observations.size());
  for (std::size_t i = 0; i < fixed.hand_eye.observations.size(); ++i) {
    CHECK(fixed.hand_eye.observations[i].marker == draw.problem.hand_eye.observations[i].marker);
  }
  const SensorAfterCResult r = solveSensorAfterC(fixed, optionsOf(cell));
  REQUIRE(r.ok());
  CHECK(errorOf(r, cell).tail<3>().norm() < 0.1);
  // As seen, a half turn off at some angles, the solve fits a wrong turn or refuses: never the truth.
  const SensorAfterCResult wrong = solveSensorAfterC(as_seen, optionsOf(cell));
  CHECK((!wrong.ok() || errorOf(wrong, cell).tail<3>().norm() > 1.0));
}

TEST_CASE("turned numbering: a square grid's quarter turns, and C counted the other way", "[calib][c_axis]") {
  AfterCCell cell = cellOf(0.0, 15.0, -1.0);
  cell.scene.rows = 7;
  cell.scene.cols = 7;
  const Board board = gridOf(cell);
  const Draw draw = drawOf(cell, movedAtEveryAngle(), 22, {}, {});
  const std::vector<int> seen = {0, 0, 0, 1, 3, 2, 2, 3, 1};
  const TurnedNumbering t = resolvedAsSeen(cell, draw, board, seen);
  // The moves show the sensor turning the other way round from the readings.
  for (const TurnedAngle& a : t.angles) {
    if (a.c_deg == 0.0) continue;  // the reference's angle
    CHECK(std::abs(std::remainder(a.turn_deg + a.c_deg, 360.0)) < 1.0);
    CHECK(a.misfit_deg < 2.0);
    CHECK(a.next_misfit_deg > 80.0);
  }
}

TEST_CASE("turned numbering: an angle without a move across Z, or moves that fit no numbering, are refused",
          "[calib][c_axis]") {
  const AfterCCell cell = cellOf(0.3, 22.0, 1.0);
  const Board board = gridOf(cell);
  TurnedNumberingOptions options;
  options.sensor_sigma_mm = cell.sensor_sigma_mm;
  options.naming.capture = [](int k) { return "capture 'k" + std::to_string(k) + "'"; };
  SECTION("one capture at 270 deg") {
    const Draw draw = drawOf(cell, defaultStops(), 23);
    const TurnedNumbering t = resolveTurnedNumbering(draw.problem, board, options);
    CHECK(t.status == Status::insufficient_data);
    CHECK(t.reason == TurnedNumberingReason::no_move_at_angle);
    // Forecast from the robot positions and C readings alone (validate), the same angle named.
    const TurnedNumberingForecast f =
        forecastTurnedNumbering(draw.problem.capture_c_deg, draw.problem.hand_eye.robot_mm, options);
    CHECK(f.reason == TurnedNumberingReason::no_move_at_angle);
    REQUIRE(f.angle >= 0);
    CHECK(f.angles[static_cast<std::size_t>(f.angle)].c_deg == 270.0);
    CHECK(f.longest_move_mm[static_cast<std::size_t>(f.angle)] == 0.0);
    CHECK_THAT(t.message, Contains("the captures at C 270.00 deg (capture 'k7') have no robot move of 10 mm") &&
                              Contains("a chessboard's corners lie the same way turned 180 deg") &&
                              Contains("use a ChArUco board"));
    CHECK(t.concerns.captures == std::vector<int>{7});
  }
  SECTION("a move along Z only at 90 deg") {
    std::vector<Stop> stops = movedAtEveryAngle();
    stops[4].move_mm = {0, 0, 40};
    const TurnedNumbering t = resolveTurnedNumbering(drawOf(cell, stops, 24).problem, board, options);
    CHECK(t.reason == TurnedNumberingReason::no_move_at_angle);
    CHECK_THAT(t.message, Contains("C 90.00 deg (capture 'k3', capture 'k4')"));
  }
  SECTION("the move at 90 deg recorded a quarter turn off, or X and Y swapped on a square grid") {
    Draw draw = drawOf(cell, movedAtEveryAngle(), 25);
    Eigen::Vector3d& robot = draw.problem.hand_eye.robot_mm[4];
    const Eigen::Vector3d move = robot - draw.problem.hand_eye.robot_mm[3];
    robot = draw.problem.hand_eye.robot_mm[3] + Eigen::Vector3d(-move.y(), move.x(), move.z());
    const TurnedNumbering t = resolveTurnedNumbering(draw.problem, board, options);
    CHECK(t.status == Status::inconsistent_moves);
    CHECK(t.reason == TurnedNumberingReason::moves_disagree);
    CHECK_THAT(t.message, Contains("the moves at C 90.00 deg (capture 'k3', capture 'k4') show the sensor turned") &&
                              Contains("by 180.0 deg (C turned 90.00)") &&
                              Contains("while the other angles' moves show C counted as declared"));
    // A square grid's numbering a quarter off would fit a move with X and Y swapped: refused too.
    AfterCCell square = cell;
    square.scene.rows = square.scene.cols = 7;
    std::vector<Stop> along_x = movedAtEveryAngle();
    along_x[4].move_mm = {50, 0, 0};
    Draw sq = drawOf(square, along_x, 27, {}, {});
    Eigen::Vector3d& r4 = sq.problem.hand_eye.robot_mm[4];
    const Eigen::Vector3d m4 = r4 - sq.problem.hand_eye.robot_mm[3];
    r4 = sq.problem.hand_eye.robot_mm[3] + Eigen::Vector3d(m4.y(), m4.x(), m4.z());
    const TurnedNumbering ts = resolveTurnedNumbering(sq.problem, gridOf(square), options);
    CHECK(ts.reason == TurnedNumberingReason::moves_disagree);
  }
  SECTION("a move the sensor did not see as long as the robot's") {
    Draw draw = drawOf(cell, movedAtEveryAngle(), 28);
    draw.problem.hand_eye.robot_mm[6] += Eigen::Vector3d(25.0, 0.0, 0.0);
    const TurnedNumbering t = resolveTurnedNumbering(draw.problem, board, options);
    CHECK(t.reason == TurnedNumberingReason::moves_disagree);
    CHECK_THAT(t.message, Contains("between capture 'k5' and capture 'k6' (C 180.00 deg)") &&
                              Contains("is not the position it was captured at"));
  }
  SECTION("the board turned 45 deg on the table for the captures at 90 deg: no numbering fits") {
    Draw draw = drawOf(cell, movedAtEveryAngle(), 29);
    const Eigen::Vector3d normal = cell.sensorAt(90.0).linear().transpose() * Eigen::Vector3d::UnitZ();
    const Eigen::Matrix3d spin = Eigen::AngleAxisd(radFromDeg(45.0), normal).toRotationMatrix();
    for (const int k : {3, 4}) {
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();
      int count = 0;
      for (const MarkerObservation& o : draw.problem.hand_eye.observations) {
        if (o.capture != k) continue;
        centre += o.sensor_mm;
        ++count;
      }
      centre /= count;
      for (MarkerObservation& o : draw.problem.hand_eye.observations) {
        if (o.capture == k) o.sensor_mm = centre + spin * (o.sensor_mm - centre);
      }
    }
    const TurnedNumbering t = resolveTurnedNumbering(draw.problem, board, options);
    CHECK(t.status == Status::inconsistent_moves);
    CHECK(t.reason == TurnedNumberingReason::no_numbering_fits);
    CHECK_THAT(t.message, Contains("C 90.00 deg") && Contains("however its markers are numbered"));
  }
  SECTION("the first capture sees too few markers") {
    Draw draw = drawOf(cell, movedAtEveryAngle(), 30);
    auto& obs = draw.problem.hand_eye.observations;
    int kept = 0;
    obs.erase(std::remove_if(obs.begin(), obs.end(), [&](const MarkerObservation& o) { return o.capture == 0 && kept++ >= 2; }),
              obs.end());
    const TurnedNumbering t = resolveTurnedNumbering(draw.problem, board, options);
    CHECK(t.reason == TurnedNumberingReason::capture_unnumbered);
    CHECK_THAT(t.message, Contains("capture 'k0', the first, numbers the board's markers for the touches") &&
                              Contains("2 markers with depth"));
  }
  SECTION("which way C turns resting on one pair of captures, and that pair's robot positions swapped") {
    // C = 0, 90 and 180 deg, two captures at 90: refused (a swap there would go unseen).
    // validate forecasts each of these from the robot positions and C readings alone.
    auto forecast = [&](const Draw& d) {
      return forecastTurnedNumbering(d.problem.capture_c_deg, d.problem.hand_eye.robot_mm, options);
    };
    std::vector<Stop> stops = defaultStops();
    stops.pop_back();  // no capture at 270
    const Draw one_line = drawOf(cell, stops, 32);
    const TurnedNumbering t = resolveTurnedNumbering(one_line.problem, board, options);
    CHECK(t.reason == TurnedNumberingReason::direction_unconfirmed);
    CHECK_THAT(t.message, Contains("which way C turns the sensor rests on the moves at C 90.00 deg alone") &&
                              Contains("whose robot positions lie on one line") &&
                              Contains("at a robot position off that line"));
    const TurnedNumberingForecast f = forecast(one_line);
    CHECK(f.reason == TurnedNumberingReason::direction_unconfirmed);
    REQUIRE(f.angle >= 0);
    CHECK(f.angles[static_cast<std::size_t>(f.angle)].c_deg == 90.0);
    CHECK(f.angles[static_cast<std::size_t>(f.rotation_angle)].c_deg == 0.0);
    // At 45 deg instead a swap there would fit neither direction: not refused.
    std::vector<Stop> at45 = stops;
    at45[3].c_deg = at45[4].c_deg = 45.0;
    const Draw d45 = drawOf(cell, at45, 35);
    const TurnedNumbering t45 = resolveTurnedNumbering(d45.problem, board, options);
    INFO(t45.message);
    CHECK(t45.ok());
    CHECK(forecast(d45).reason == TurnedNumberingReason::none);
    // Three positions off one line at 90 deg: not refused either.
    std::vector<Stop> three = stops;
    three.push_back({90, {-30, 40, 0}});
    const Draw d3 = drawOf(cell, three, 36);
    const TurnedNumbering t3 = resolveTurnedNumbering(d3.problem, board, options);
    INFO(t3.message);
    CHECK(t3.ok());
    CHECK(forecast(d3).reason == TurnedNumberingReason::none);
    // With 270 deg moved too, the pair at 90 swapped is refused: the angles disagree on C's direction.
    Draw draw = drawOf(cell, movedAtEveryAngle(), 33);
    const TurnedNumberingForecast every = forecast(draw);
    CHECK(every.reason == TurnedNumberingReason::none);
    CHECK(every.angles.size() == 4);
    for (const double longest : every.longest_move_mm) CHECK(longest >= 10.0);
    std::swap(draw.problem.hand_eye.robot_mm[3], draw.problem.hand_eye.robot_mm[4]);
    const TurnedNumbering swapped = resolveTurnedNumbering(draw.problem, board, options);
    CHECK(swapped.reason == TurnedNumberingReason::moves_disagree);
    // Either way round one angle is off: both are named.
    CHECK_THAT(swapped.message, Contains("the moves at C 90.00 deg (capture 'k3', capture 'k4') and C 270.00 deg") &&
                                    Contains("no one way of counting C fits every angle's moves") &&
                                    Contains("two positions swapped"));
  }
  SECTION("two captures at one C angle, one of them mirrored") {
    Draw draw = drawOf(cell, movedAtEveryAngle(), 34);
    for (MarkerObservation& o : draw.problem.hand_eye.observations) {
      if (o.capture == 6) o.sensor_mm.x() = -o.sensor_mm.x();
    }
    const TurnedNumbering t = resolveTurnedNumbering(draw.problem, board, options);
    CHECK(t.reason == TurnedNumberingReason::turned_within_angle);
    CHECK_THAT(t.message, Contains("capture 'k6' sees the board turned or mirrored against capture 'k5' at the same C "
                                   "angle (180.00 deg)"));
  }
  SECTION("an asymmetric circle grid, and ChArUco (nothing to resolve)") {
    const Draw draw = drawOf(cell, movedAtEveryAngle(), 26);
    Board asymmetric = board;
    asymmetric.pattern = Pattern::asymmetric_circles;
    CHECK(resolveTurnedNumbering(draw.problem, asymmetric, options).status == Status::invalid_input);
    const TurnedNumbering c = resolveTurnedNumbering(draw.problem, Board::charuco(10, 8, 15.0, 11.0, "DICT_5X5_100"), options);
    CHECK(c.ok());
    CHECK(std::all_of(c.quarters.begin(), c.quarters.end(), [](int q) { return q == 0; }));
  }
}

TEST_CASE("turned numbering: the first capture at an angle whose moves do not give the rotation", "[calib][c_axis]") {
  const AfterCCell cell = cellOf(0.3, 22.0, 1.0);
  const Board board = gridOf(cell);
  // Capture 0 at C = 90 with one move; the rotation from the three captures at C = 0.
  const std::vector<Stop> stops = {{90, {0, 0, 0}},    {90, {40, 30, 0}},  {0, {0, 0, 0}},   {0, {60, 0, 0}},
                                   {0, {0, 60, 0}},    {180, {0, 0, 0}},   {180, {-30, 40, 0}}, {270, {0, 0, 0}},
                                   {270, {30, -40, 0}}};
  const Draw draw = drawOf(cell, stops, 31);
  const std::vector<int> seen = {0, 0, 2, 2, 2, 0, 2, 2, 0};
  const TurnedNumbering t = resolvedAsSeen(cell, draw, board, seen);
  CHECK(t.reference_capture == 0);
  CHECK(t.rotation_angle == 1);  // C = 0, the second angle met
}
