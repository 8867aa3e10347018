// A gantry head's rotary C axis, sensor before C (issue 29): dataset.yaml's c_axis and c_deg, the
// touches corrected by the axis before the hand-eye solve (prepareCAxis), calibration.yaml's
// version 2 and `locate --c`, and the simulator's C axis through the command line against its truth.
#include "cli_runner.h"
#include "test_support.h"

#include <gantrycal/calib/angles.h>
#include <gantrycal/calib/c_axis/sensor_after_c.h>
#include <gantrycal/pipeline/c_axis.h>
#include <gantrycal/pipeline/dataset.h>
#include <gantrycal/pipeline/export.h>
#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/pipeline/regression.h>
#include <gantrycal/pipeline/runner.h>
#include <gantrycal/pipeline/simulator.h>
#include <gantrycal/pipeline/truth.h>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace gantrycal;
using namespace gantrycal::pipeline;
using Catch::Matchers::Contains;
using test::runCli;
using test::runCliUnchecked;

namespace {

/// A dataset of 3 captures whose touches are `touches` (the C axis declared).
std::string datasetText(const std::string& touches, const std::string& c_axis = "c_axis: {sensor: before_c}\n",
                        const std::string& capture_c = "") {
  return "format: gantrycal-dataset/1\n" + c_axis +
         "board: {pattern: chessboard, rows: 7, cols: 9, spacing: 15.0}\n"
         "captures:\n"
         "  - {id: origin, cloud: a.pcd, robot: [270, 370, 347]" + capture_c + "}\n"
         "  - {id: x, cloud: b.pcd, robot: [330, 370, 347]" + capture_c + "}\n"
         "  - {id: y, cloud: c.pcd, robot: [270, 430, 347]" + capture_c + "}\n" + touches;
}

const std::string kTouches =
    "contacts:\n"
    "  - {marker: [0, 0], base: [300, 400, 4], c_deg: 0}\n"
    "  - {marker: [0, 0], base: [310, 420, 4], c_deg: 90}\n"
    "  - {marker: [6, 8], base: [420, 310, 4], c_deg: 0}\n"
    "checks:\n"
    "  - {marker: [3, 4], base: [360, 360, 4], c_deg: -45.5}\n";

std::string parseError(const std::string& text) {
  try {
    parseDataset(text, "/cell/dataset.yaml");
  } catch (const DatasetError& e) {
    return e.what();
  }
  FAIL("no DatasetError for:\n" << text);
  return {};
}

/// A cell with a C axis: the board's markers at base (board + origin), the axis `axis`, each touch
/// the controller's position that puts the TCP on its marker at its angle, with touch noise.
struct CAxisCell {
  Board board = Board::chessboard(7, 9, 15.0);
  Eigen::Vector3d origin{250.0, 300.0, 4.0};
  TruthCAxis axis;
  std::mt19937_64 rng{29};
  double sigma_mm = 0.03;

  CAxisCell() {
    axis.direction = Eigen::Vector3d(std::tan(0.3 * M_PI / 180.0), 0.0, 1.0).normalized();
    axis.tcp_offset_mm = Eigen::Vector3d(20.0, -12.0, 0.0);
    axis.tcp_offset_mm -= axis.direction * axis.direction.dot(axis.tcp_offset_mm);
  }
  Eigen::Vector3d markerBase(const MarkerRef& m) const {
    const Eigen::Vector2d p = board.position(m);
    return origin + Eigen::Vector3d(p.x(), p.y(), 0.0);
  }
  TouchEntry touch(const MarkerRef& m, double c_deg) {
    std::normal_distribution<double> noise(0.0, sigma_mm);
    TouchEntry t;
    t.marker = m;
    t.c_deg = c_deg;
    t.base_mm = markerBase(m) - axis.tcpOffsetAt(c_deg) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    return t;
  }
  /// [6, 8] at 0, then marker [0, 0] at 0, 60, ..., 300 deg; checks at -150, -20, 75 and 160 deg.
  Dataset dataset() {
    Dataset ds;
    ds.file = "/cell/dataset.yaml";
    ds.board = board;
    ds.c_axis = CAxisSpec{CAxisSensor::before_c, 2, false};
    // A contact at C = 0 first: the fit's touch k is contacts[k + 1] (the indices are mapped).
    ds.contacts.push_back(touch({6, 8}, 0.0));
    for (const double c : {0.0, 60.0, 120.0, 180.0, 240.0, 300.0}) ds.contacts.push_back(touch({0, 0}, c));
    const MarkerRef checks[] = {{3, 4}, {1, 7}, {5, 2}, {2, 2}};
    const double angles[] = {-150.0, -20.0, 75.0, 160.0};
    for (int k = 0; k < 4; ++k) ds.checks.push_back(touch(checks[k], angles[k]));
    return ds;
  }
};

calib::NoiseModel noiseOf(double sigma_mm) {
  calib::NoiseModel n;
  n.contact_sigma_mm = sigma_mm;
  n.robot_sigma_mm = 0.01;
  return n;
}

}  // namespace

TEST_CASE("c axis: dataset.yaml takes c_axis and c_deg, and refuses them where they cannot be", "[c_axis][dataset]") {
  const Dataset ds = parseDataset(datasetText(kTouches), "/cell/dataset.yaml");
  REQUIRE(ds.c_axis);
  CHECK(ds.c_axis->sensor == CAxisSensor::before_c);
  CHECK(ds.c_axis->line == 2);
  REQUIRE(ds.contacts.size() == 3);  // marker [0, 0] twice: at two angles
  CHECK(ds.contacts[1].c_deg == 90.0);
  CHECK(ds.checks[0].c_deg == -45.5);
  CHECK_FALSE(ds.captures[0].c_deg);  // before C the sensor does not turn: a capture's angle is optional

  // Written and read back as given.
  const auto dir = test::scratchDir("c_axis_dataset");
  saveDataset(ds, dir / "dataset.yaml");
  const std::string written = readFile(dir / "dataset.yaml");
  CHECK_THAT(written, Contains("c_axis: {sensor: before_c}"));
  CHECK_THAT(written, Contains("c_deg: -45.5"));
  const Dataset back = loadDataset(dir);
  REQUIRE(back.c_axis);
  CHECK(back.contacts[1].c_deg == 90.0);
  CHECK(back.contacts[1].base_mm.isApprox(ds.contacts[1].base_mm));
  // A dataset without a C axis writes no C keys.
  const Dataset plain = parseDataset(datasetText(
      "contacts:\n  - {marker: [0, 0], base: [300, 400, 4]}\n", ""), "/cell/dataset.yaml");
  CHECK_FALSE(plain.c_axis);
  saveDataset(plain, dir / "plain.yaml");
  CHECK(readFile(dir / "plain.yaml").find("c_") == std::string::npos);

  // The refusals, each naming the key and what to do.
  CHECK_THAT(parseError(datasetText(kTouches, "")),
             Contains("'contacts[0].c_deg'") && Contains("add c_axis: {sensor: before_c}"));
  CHECK_THAT(parseError(datasetText("contacts:\n  - {marker: [0, 0], base: [300, 400, 4]}\n")),
             Contains("'contacts[0]'") && Contains("needs 'c_deg'"));
  CHECK_THAT(parseError(datasetText("contacts:\n  - {marker: [0, 0], base: [300, 400, 4], c_deg: 0}\n"
                                    "  - {marker: [0, 0], base: [300, 400, 4], c_deg: 0.001}\n")),
             Contains("'contacts[1].marker'") && Contains("at the same C angle"));
  CHECK_THAT(parseError(datasetText("contacts:\n  - {marker: [0, 0], base: [300, 400, 4], c_deg: 1e7}\n")),
             Contains("'contacts[0].c_deg'") && Contains("100000 deg"));
  CHECK_THAT(parseError(datasetText(kTouches, "c_axis: {sensor: on_c}\n")),
             Contains("'c_axis.sensor'") && Contains("use before_c"));
  CHECK_THAT(parseError(datasetText(kTouches, "c_axis: before_c\n")), Contains("expected {sensor: before_c}"));
  // After C the sensor turns with the tool: every capture says its angle.
  CHECK_THAT(parseError(datasetText(kTouches, "c_axis: {sensor: after_c}\n")),
             Contains("'captures[0]'") && Contains("every capture says its angle"));
  CHECK(parseDataset(datasetText(kTouches, "c_axis: {sensor: after_c}\n", ", c_deg: 0"), "/cell/dataset.yaml")
            .captures[2].c_deg == 0.0);
  // A fixed sensor cannot turn with C.
  const std::string fixed = "format: gantrycal-dataset/1\nmounting: eye_to_hand\nc_axis: {sensor: after_c}\n"
                            "board: {pattern: chessboard, rows: 7, cols: 9, spacing: 15.0}\n"
                            "captures:\n  - {id: a, cloud: a.pcd}\n" + kTouches;
  CHECK_THAT(parseError(fixed), Contains("'c_axis.sensor'") && Contains("cannot turn with the C axis"));
}

TEST_CASE("c axis: prepareCAxis puts each touch where the TCP stood, from the axis the contacts measure",
          "[c_axis][runner]") {
  CAxisCell cell;
  const Dataset ds = cell.dataset();
  const CAxisPreparation p = prepareCAxis(ds, noiseOf(cell.sigma_mm));
  INFO(p.error);
  REQUIRE(p.refusal.empty());
  REQUIRE(p.axis);
  REQUIRE(p.axis->ok());
  // The axis as the cell has it, within its own 3 sigma.
  CHECK(std::acos(std::min(1.0, p.axis->direction_base.dot(cell.axis.direction))) * 180.0 / M_PI <
        3.0 * p.axis->tilt_sigma_deg + 1e-9);
  CHECK((p.axis->offset_mm - cell.axis.tcp_offset_mm).norm() < 3.0 * 1.5 * p.axis->offset_sigma_mm);
  // One contact per marker: [6, 8] as touched at C = 0, [0, 0] at the position its 6 touches give it.
  REQUIRE(p.dataset.contacts.size() == 2);
  CHECK(p.dataset.contacts[0].label == "contacts[0]");
  CHECK(p.dataset.contacts[0].base_mm == ds.contacts[0].base_mm);
  CHECK_FALSE(p.dataset.contacts[0].c_corrected);
  CHECK(p.dataset.contacts[1].label == "contacts[1], [2], [3], [4], [5] and [6] at 6 C angles");
  CHECK((p.dataset.contacts[1].base_mm - cell.markerBase({0, 0})).norm() < 3.0 * cell.sigma_mm);
  CHECK(p.dataset.contacts[1].c_corrected);
  REQUIRE(p.axis_contacts == std::vector<int>{1, 2, 3, 4, 5, 6});
  // Each check where the TCP stood: within the touch noise and the axis's own error of its marker,
  // where as written it is up to twice the TCP's radius (46.6 mm) off.
  REQUIRE(p.dataset.checks.size() == 4);
  for (std::size_t k = 0; k < 4; ++k) {
    INFO("checks[" << k << "]");
    const Eigen::Vector3d truth = cell.markerBase(ds.checks[k].marker);
    CHECK((ds.checks[k].base_mm - truth).norm() > 5.0);
    CHECK((p.dataset.checks[k].base_mm - truth).norm() < 4.0 * cell.sigma_mm + 2.0 * 3.0 * p.axis->offset_sigma_mm);
    CHECK(p.dataset.checks[k].label == "checks[" + std::to_string(k) + "] at C = " +
                                           std::to_string(static_cast<int>(ds.checks[k].c_deg.value())) + " deg");
    CHECK_FALSE(p.dataset.checks[k].c_deg);
    // What the axis's error adds to it: part of its expected error.
    CHECK(p.dataset.checks[k].c_corrected);
    const double axis_sigma = std::sqrt(p.dataset.checks[k].c_covariance_mm2.trace());
    CHECK(axis_sigma > 0.005);
    CHECK(axis_sigma < 0.2);
  }
  CHECK(p.warnings.empty());
  // The hand-eye problem carries those covariances to the checks' expected error.
  const calib::HandEyeProblem problem = makeProblem(p.dataset, {});
  REQUIRE(problem.check_covariance_mm2.size() == 4);
  CHECK(problem.check_covariance_mm2[1].isApprox(p.dataset.checks[1].c_covariance_mm2));
  CHECK(problem.contact_covariance_mm2.empty());  // no contact touched once away from C = 0
}

TEST_CASE("c axis: a contact touched once away from C = 0 is moved by the axis and weighed by its error there",
          "[c_axis][runner]") {
  CAxisCell cell;
  Dataset ds = cell.dataset();
  ds.contacts.push_back(cell.touch({6, 0}, 180.0));
  const CAxisPreparation p = prepareCAxis(ds, noiseOf(cell.sigma_mm));
  INFO(p.error);
  REQUIRE(p.refusal.empty());
  REQUIRE(p.dataset.contacts.size() == 3);
  const TouchEntry& turned = p.dataset.contacts[2];
  CHECK(turned.label == "contacts[7] at C = 180 deg");
  CHECK((turned.base_mm - cell.markerBase({6, 0})).norm() < 4.0 * cell.sigma_mm + 3.0 * 2.0 * p.axis->offset_sigma_mm);
  // At a half turn the axis's error is twice its offset's: it weighs the contact in the solves.
  const double axis_sigma = std::sqrt(turned.c_covariance_mm2.trace() / 2.0);
  CHECK(axis_sigma == Approx(2.0 * p.axis->offset_sigma_mm).epsilon(0.3));
  for (const auto& problem_covariances :
       {makeProblem(p.dataset, {}).contact_covariance_mm2, makeEyeToHandProblem(p.dataset, {}).contact_covariance_mm2}) {
    REQUIRE(problem_covariances.size() == 3);
    CHECK(problem_covariances[0].isZero());
    CHECK(problem_covariances[1].isZero());  // [0, 0] at its 6 angles: the position the fit gives it
    CHECK(problem_covariances[2].isApprox(turned.c_covariance_mm2));
  }
}

TEST_CASE("c axis: prepareCAxis says what the touches cannot give, and refuses a sensor after C", "[c_axis][runner]") {
  CAxisCell cell;
  const calib::NoiseModel noise = noiseOf(cell.sigma_mm);

  SECTION("every touch at C = 0: nothing measured, nothing corrected, said") {
    Dataset ds = cell.dataset();
    ds.contacts = {cell.touch({0, 0}, 0.0), cell.touch({6, 8}, 0.0)};
    ds.checks = {cell.touch({3, 4}, 0.0)};
    const CAxisPreparation p = prepareCAxis(ds, noise);
    CHECK(p.refusal.empty());
    CHECK_FALSE(p.axis);
    REQUIRE(p.warnings.size() == 1);
    CHECK_THAT(p.warnings[0], Contains("every touch is at C = 0 deg") && Contains("touch one marker at 4 or more C angles"));
    CHECK(p.dataset.contacts[1].base_mm == ds.contacts[1].base_mm);
  }
  SECTION("a check away from C = 0 and no axis measured: refused, the check named") {
    Dataset ds = cell.dataset();
    ds.contacts = {cell.touch({0, 0}, 0.0), cell.touch({6, 8}, 0.0)};
    ds.checks[0].line = 31;
    const CAxisPreparation p = prepareCAxis(ds, noise);
    CHECK(p.refusal == "c_axis_not_measured");
    CHECK_THAT(p.error, Contains("/cell/dataset.yaml:31: checks[0]"));
    CHECK_THAT(p.error, Contains("checks[0] (marker [3, 4] at C = -150 deg) is a touch away from C = 0") &&
                            Contains("touch one marker with the TCP at C = 0, 90, 180 and 270 deg"));
  }
  SECTION("too short an arc: refused with the solver's reason") {
    Dataset ds = cell.dataset();
    ds.contacts.clear();
    for (const double c : {0.0, 20.0, 40.0, 60.0}) ds.contacts.push_back(cell.touch({0, 0}, c));
    const CAxisPreparation p = prepareCAxis(ds, noise);
    CHECK(p.refusal == "c_axis_not_measured");
    CHECK_THAT(p.error, Contains("contacts[1] (marker [0, 0] at C = 20 deg) is a touch away from C = 0") &&
                            Contains("cover 60.0 deg of the turn"));
  }
  SECTION("a C angle typed wrong: refused, the touch named by its dataset key") {
    Dataset ds = cell.dataset();
    for (std::size_t i = 0; i < ds.contacts.size(); ++i) ds.contacts[i].line = 10 + static_cast<int>(i);
    ds.contacts[4].c_deg = 190.0;  // touched at 180
    const CAxisPreparation p = prepareCAxis(ds, noise);
    CHECK(p.refusal == "c_axis_touches_disagree");
    CHECK_THAT(p.error, Contains("/cell/dataset.yaml:14: the C axis") &&
                            Contains("contacts[4] (marker [0, 0] at C = 190.00 deg) stands out") &&
                            Contains("touch it again"));
  }
  SECTION("the TCP on the axis: nothing needs calibrating, the touches used as they are") {
    cell.axis.tcp_offset_mm.setZero();
    const Dataset ds = cell.dataset();
    const CAxisPreparation p = prepareCAxis(ds, noise);
    CHECK(p.refusal.empty());
    REQUIRE(p.axis);
    CHECK(p.axis->status == calib::ToolAxisStatus::tool_on_axis);
    REQUIRE_FALSE(p.warnings.empty());
    CHECK_THAT(p.warnings.back(), Contains("nothing needs calibrating") && Contains("used as they are"));
    // One contact per marker: [0, 0]'s six touches at their mean, as one contact.
    REQUIRE(p.dataset.contacts.size() == 2);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int i = 1; i <= 6; ++i) mean += ds.contacts[static_cast<std::size_t>(i)].base_mm / 6.0;
    CHECK((p.dataset.contacts[1].base_mm - mean).norm() < 1e-12);
    CHECK(p.dataset.contacts[0].base_mm == ds.contacts[0].base_mm);
    CHECK(p.dataset.checks[2].base_mm == ds.checks[2].base_mm);
  }
  SECTION("a sensor after C: the touches as touched (the after-C solve applies the axis); an asymmetric grid refused") {
    Dataset ds = cell.dataset();
    ds.c_axis->sensor = CAxisSensor::after_c;
    REQUIRE(ds.board.pattern == Pattern::chessboard);
    // A chessboard is renumbered from the moves at each angle (the runner): not refused here.
    CHECK(prepareCAxis(ds, noise).refusal.empty());
    ds.board.pattern = Pattern::asymmetric_circles;
    const CAxisPreparation grid = prepareCAxis(ds, noise);
    CHECK(grid.refusal == "c_axis_after_c");
    CHECK_THAT(grid.error, Contains("/cell/dataset.yaml:2: 'c_axis'") && Contains("an asymmetric circle grid") &&
                               Contains("Use a ChArUco board") && Contains("a chessboard or a symmetric circle grid") &&
                               Contains("capture and touch at one C angle only"));
    ds.board = calib::Board::charuco(8, 6, 20.0, 15.0, "DICT_5X5_100");
    ds.contacts.resize(2);
    for (std::size_t i = 0; i < 2; ++i) {
      ds.contacts[i].marker = MarkerRef{0, 0, 3};
      ds.contacts[i].c_deg = 90.0 * static_cast<double>(i + 1);
    }
    ds.contacts[1].base_mm = Eigen::Vector3d(4, 5, 6);
    ds.checks.clear();
    const CAxisPreparation charuco = prepareCAxis(ds, noise);
    CHECK(charuco.refusal.empty());
    CHECK_FALSE(charuco.axis);
    REQUIRE(charuco.dataset.contacts.size() == 2);
    CHECK(charuco.dataset.contacts[1].base_mm == Eigen::Vector3d(4, 5, 6));
    CHECK_FALSE(charuco.dataset.contacts[1].c_corrected);
  }
  SECTION("no C axis: the dataset as it is") {
    Dataset ds = cell.dataset();
    ds.c_axis.reset();
    const CAxisPreparation p = prepareCAxis(ds, noise);
    CHECK(p.refusal.empty());
    CHECK_FALSE(p.axis);
    CHECK(p.dataset.contacts.size() == ds.contacts.size());
  }
}

TEST_CASE("c axis: calibration.yaml version 2 carries the axis, version 1 is read as before", "[c_axis][export]") {
  const std::string head =
      "mounting: eye_in_hand\ntransform: tool_T_sensor\nunits: mm\n"
      "rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\ntranslation: [10, 20, 30]\n";
  const std::string axis =
      "c_axis:\n  sensor: before_c\n  direction: [0, 0, 1]\n  tcp_offset: [20, 0, 0]\n  tcp_offset_sigma_mm: 0.01\n"
      "  encoder_scale: 1\n";
  const CalibrationFile c = parseCalibrationYaml("format: gantrycal-calibration/2\n" + head + axis, "calibration.yaml");
  REQUIRE(c.c_axis);
  CHECK(c.c_axis->radius_mm == 20.0);
  // The TCP 20 mm along +X of the axis at C = 0; at C = 90 it stands 20 mm along +Y of it: 20 mm
  // back in X and 20 mm on in Y, so the controller goes 20 mm on in X and back in Y for a target.
  const Eigen::Vector3d target(300, 400, 5);
  CHECK(robotForTcp(c, target, 0.0).isApprox(target));
  CHECK((robotForTcp(c, target, 90.0) - Eigen::Vector3d(320, 380, 5)).norm() < 1e-9);
  CHECK((robotForTcp(c, target, 180.0) - Eigen::Vector3d(340, 400, 5)).norm() < 1e-9);
  // A controller whose Z counts downwards gets its own numbers.
  const CalibrationFile flipped =
      parseCalibrationYaml("format: gantrycal-calibration/2\n" + head + axis + "robot_axes: [x, y, -z]\n", "c.yaml");
  CHECK((robotForTcp(flipped, target, 90.0) - Eigen::Vector3d(320, 380, -5)).norm() < 1e-9);

  const CalibrationFile v1 = parseCalibrationYaml("format: gantrycal-calibration/1\n" + head, "calibration.yaml");
  CHECK_FALSE(v1.c_axis);
  CHECK_THROWS_WITH(robotForTcp(v1, target, 30.0), Contains("has no C axis"));
  auto error = [&](const std::string& text) {
    try {
      parseCalibrationYaml(text, "calibration.yaml");
    } catch (const CalibrationFileError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK_THAT(error("format: gantrycal-calibration/1\n" + head + axis), Contains("'c_axis'") && Contains("version 1"));
  CHECK_THAT(error("format: gantrycal-calibration/3\n" + head), Contains("'format'"));
  CHECK_THAT(error("format: gantrycal-calibration/2\n" + head +
                   "c_axis: {sensor: before_c, direction: [1, 0, 0], tcp_offset: [0, 0, 20], encoder_scale: 1}\n"),
             Contains("'c_axis.direction'"));
  CHECK_THAT(error("format: gantrycal-calibration/2\n" + head +
                   "c_axis: {sensor: before_c, direction: [0, 0, 1], tcp_offset: [20, 0, 1], encoder_scale: 1}\n"),
             Contains("'c_axis.tcp_offset'") && Contains("perpendicular"));
  CHECK_THAT(error("format: gantrycal-calibration/2\n" + head +
                   "c_axis: {sensor: before_c, direction: [0, 0, 1], tcp_offset: [20, 0, 0], encoder_scale: 3}\n"),
             Contains("'c_axis.encoder_scale'"));
  const CalibrationFile on_axis = parseCalibrationYaml(
      "format: gantrycal-calibration/2\n" + head + "c_axis: {sensor: before_c, tcp_on_axis: true}\n", "c.yaml");
  REQUIRE(on_axis.c_axis);
  CHECK(robotForTcp(on_axis, target, 137.0).isApprox(target));
  CHECK_FALSE(on_axis.c_sensor_after);
  // A sensor after C: the same axis, the sensor turning about it (sensor_after_c.h (1)); located
  // points need the C angle they were seen at.
  CHECK_THAT(error("format: gantrycal-calibration/2\n" + head +
                   "c_axis: {sensor: sideways, direction: [0, 0, 1], tcp_offset: [20, 0, 0], encoder_scale: 1}\n"),
             Contains("'c_axis.sensor'") && Contains("after_c"));
  CHECK_THAT(error("format: gantrycal-calibration/2\n" + head + "c_axis: {sensor: after_c, tcp_on_axis: true}\n"),
             Contains("'c_axis.tcp_on_axis'") && Contains("before_c only"));
  const CalibrationFile after = parseCalibrationYaml(
      "format: gantrycal-calibration/2\n" + head +
          "c_axis: {sensor: after_c, direction: [0, 0, 1], tcp_offset: [20, 0, 0], encoder_scale: 1}\n",
      "after.yaml");
  REQUIRE(after.c_axis);
  CHECK(after.c_sensor_after);
  CHECK_FALSE(after.c_joint_covariance);
  CHECK_THAT(error("format: gantrycal-calibration/2\nmounting: eye_to_hand\ntransform: base_T_sensor\nunits: mm\n"
                   "rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\ntranslation: [10, 20, 30]\n"
                   "c_axis: {sensor: after_c, direction: [0, 0, 1], tcp_offset: [20, 0, 0], encoder_scale: 1}\n"),
             Contains("'c_axis.sensor'") && Contains("eye_to_hand sensor does not turn"));
  CHECK_THAT(error("format: gantrycal-calibration/2\n" + head +
                   "c_axis: {sensor: before_c, direction: [0, 0, 1], tcp_offset: [20, 0, 0], encoder_scale: 1, "
                   "joint_covariance: [[1]]}\n"),
             Contains("'c_axis.joint_covariance'") && Contains("after_c only"));
  CHECK_THAT(error("format: gantrycal-calibration/2\n" + head +
                   "c_axis: {sensor: after_c, direction: [0, 0, 1], tcp_offset: [20, 0, 0], encoder_scale: 1, "
                   "joint_covariance: [[1, 2], [2, 1]]}\n"),
             Contains("'c_axis.joint_covariance'") && Contains("11 rows of 11"));
  CHECK_THROWS_WITH(locatePoint(after, Eigen::Vector3d(1, 2, 300), target), Contains("after.yaml") && Contains("--seen-c"));
  CHECK_THROWS_WITH(locatePoint(c, Eigen::Vector3d(1, 2, 300), target, Eigen::Matrix3d::Identity(), 90.0),
                    Contains("leave out --seen-c"));
  // At C = 0 as without an axis; at 180 the point turned half about the axis through the robot
  // position less the TCP's offset.
  const Eigen::Vector3d p(1, 2, 300);
  const LocatedPoint at0 = locatePoint(after, p, target, Eigen::Matrix3d::Identity(), 0.0);
  const LocatedPoint plain = locatePoint(v1, p, target);
  CHECK((at0.base_mm - plain.base_mm).norm() < 1e-9);
  const LocatedPoint at180 = locatePoint(after, p, target, Eigen::Matrix3d::Identity(), 180.0);
  const Eigen::Vector3d axis_at = target - Eigen::Vector3d(20, 0, 0);
  const Eigen::Vector3d half = plain.base_mm - axis_at;
  CHECK((at180.base_mm - (axis_at + Eigen::Vector3d(-half.x(), -half.y(), half.z()))).norm() < 1e-9);
}

namespace {

/// The numbers in brackets on the line of `text` starting with `head`.
Eigen::Vector3d bracketed(const std::string& text, const std::string& head) {
  const auto at = text.find(head);
  REQUIRE(at != std::string::npos);
  const auto open = text.find('[', at + head.size());
  const auto close = text.find(']', open);
  REQUIRE(open != std::string::npos);
  REQUIRE(close != std::string::npos);
  std::string inside = text.substr(open + 1, close - open - 1);
  for (char& ch : inside) ch = ch == ',' ? ' ' : ch;
  std::istringstream in(inside);
  Eigen::Vector3d v;
  in >> v.x() >> v.y() >> v.z();
  REQUIRE_FALSE(in.fail());
  return v;
}

/// `locate --point P --robot R --c C` for 3 markers the first capture saw and 3 angles: the
/// controller's position printed (in `axes`) against the truth's, each axis within 3.5 of its
/// printed sigma.
void checkLocateAtC(const fs::path& calibration, const Truth& truth, const calib::RobotAxes& axes) {
  const TruthCapture& first = truth.captures.front();
  const Eigen::Vector3d robot = first.robot_reported_mm;  // in base: written in the controller's axes below
  const Eigen::Vector3d robot_numbers = axes.toController(robot);
  for (const std::size_t m : {std::size_t{20}, std::size_t{31}, std::size_t{47}}) {
    const Eigen::Vector3d& p = first.markers[m].sensor_mm;
    for (const double c_deg : {-135.0, 33.0, 210.0}) {
      const auto l = runCli(fmt::format("locate {} --robot {} {} {} --point {} {} {} --c {}",
                                        test::shellQuote(calibration.string()), robot_numbers.x(), robot_numbers.y(),
                                        robot_numbers.z(), p.x(), p.y(), p.z(), c_deg));
      const std::string head = fmt::format("robot for the TCP on it at C = {:g} deg: ", c_deg);
      const Eigen::Vector3d printed = bracketed(l.output, head);
      const Eigen::Vector3d expected =
          axes.toController(truth.markers_base_mm[m].second - truth.c_axis->tcpOffsetAt(c_deg));
      const Eigen::Vector3d robot_sigma = bracketed(l.output.substr(l.output.find(head)), "sigma: ");
      INFO("marker " << m << ", C = " << c_deg << ": " << l.output);
      for (int i = 0; i < 3; ++i) CHECK(std::abs(printed(i) - expected(i)) < 3.5 * robot_sigma(i) + 0.005);
    }
  }
}

/// The demo's cell at 400 x 320 on a clear table with a C axis before the sensor: the axis tilted
/// (0.4, -0.2) deg, the TCP (30, 12) mm off it, the encoder reading 0.5 % more than the axis turns.
SimulatorOptions beforeCDemoCell(std::uint64_t seed) {
  SimulatorOptions o = simulatorPreset("demo");
  o.seed = seed;
  o.width_px = 400;
  o.height_px = 320;
  o.clutter_count = 0;
  o.c_axis = true;
  o.c_offset_mm = Eigen::Vector3d(30.0, 12.0, 0.0);
  o.c_tilt_deg = Eigen::Vector2d(0.4, -0.2);
  o.c_encoder_scale = 1.005;
  return o;
}

}  // namespace

TEST_CASE("cli c axis: simulate a C axis, calibrate it, and locate --c puts the TCP on held-out markers",
          "[cli][c_axis]") {
  const auto dir = test::scratchDir("cli_c_axis");
  SimulatorOptions o = beforeCDemoCell(29);
  o.check_count = 6;
  simulateDataset(o, dir);
  const Truth truth = loadTruth(dir);
  REQUIRE(truth.c_axis);

  // validate says what calibrate will make of the touches.
  const auto v = runCli("validate " + test::shellQuote(dir.string()));
  CHECK_THAT(v.output, Contains("C axis: sensor before_c; the contacts at 6 C angles") && Contains("C axis: tilt"));
  const auto out = dir / "out";
  const auto r = runCli("calibrate " + test::shellQuote(dir.string()) + " --out " + test::shellQuote(out.string()));
  CHECK_THAT(r.output, Contains("C axis: tilt") && Contains("6 angles over 300 deg"));
  CHECK_THAT(r.output, Contains("verdict: PASS"));
  const CalibrationFile c = loadCalibrationFile(out / "calibration.yaml");
  CHECK_THAT(readFile(out / "calibration.yaml"), Contains("format: gantrycal-calibration/2"));
  REQUIRE(c.c_axis);
  const calib::ToolAxisResult& a = *c.c_axis;
  // Against the truth, each within 3 of its own sigma.
  const double tilt_error_deg = std::acos(std::min(1.0, a.direction_base.dot(truth.c_axis->direction))) * 180.0 / M_PI;
  CHECK(tilt_error_deg < 3.0 * 1.5 * a.tilt_sigma_deg);
  CHECK(std::abs(a.radius_mm - truth.c_axis->tcp_offset_mm.norm()) < 3.0 * a.radius_sigma_mm);
  CHECK(std::abs(a.encoder_scale - truth.c_axis->encoder_scale) < 3.0 * a.encoder_scale_sigma);
  // The encoder's 0.5 % is beyond its noise: said.
  CHECK_THAT(r.output, Contains("warning: C axis: the C encoder reads 0.") && Contains("less than the axis turns"));
  const nlohmann::json report = nlohmann::json::parse(readFile(out / "report.json"));
  CHECK(report["c_axis"]["status"] == "ok");
  REQUIRE(report["c_axis"]["touches"].size() == 6);
  CHECK(report["c_axis"]["touches"][1]["contact"] == "contacts[1]");
  CHECK(report["c_axis"]["touches"][1]["c_deg"] == 60.0);
  CHECK(report["c_axis"]["touches"][1]["residual_mm"].get<double>() < 0.3);
  const std::string html = readFile(out / "report.html");
  CHECK_THAT(html, Contains("<section id='c-axis'><h2>C axis</h2>") && Contains("<a href='#c-axis'>C axis</a>"));

  // locate --c, as an integrator uses it: a marker the contacts did not touch, as the first
  // capture's sensor saw it (its true sensor position), at angles the touches did not use; the
  // controller's position printed against the truth's, within the 1 sigma printed.
  checkLocateAtC(out / "calibration.yaml", truth, calib::RobotAxes{});
  // The exports hold the transform, which holds at any C, and say where the axis is.
  const auto tf2 = runCli("export " + test::shellQuote((out / "calibration.yaml").string()) + " --format tf2");
  CHECK_THAT(tf2.output, Contains("static_transform_publisher") && Contains("also holds the C axis") &&
                             Contains("gantrycal locate --c DEG"));
  // A contact's C angle typed wrong: validate and calibrate refuse it before any capture is processed.
  {
    Dataset typo = loadDataset(dir);
    typo.contacts[3].c_deg = 190.0;  // touched at 180
    const auto typo_dir = dir / "typo";
    fs::create_directories(typo_dir);
    saveDataset(typo, typo_dir / "dataset.yaml");
    const auto tv = runCliUnchecked("validate " + test::shellQuote(typo_dir.string()));
    CHECK(tv.code == 0);  // the touches' verdict is calibrate's, with its priors: said here
    CHECK_THAT(tv.output, Contains("warning: with the default noise priors calibrate refuses these touches") &&
                              Contains("contacts[3] (marker [6, 0] at C = 190.00 deg) stands out") &&
                              Contains("code: c_axis_touches_disagree"));
    const auto tc = runCliUnchecked("calibrate " + test::shellQuote(typo_dir.string()) + " --out " +
                                    test::shellQuote((typo_dir / "out").string()));
    CHECK(tc.code == 1);
    CHECK_THAT(tc.output, Contains("typo/dataset.yaml:") && Contains("stands out"));
    CHECK(tc.output.find("capture origin") == std::string::npos);  // refused before any capture is processed
    const nlohmann::json refused = nlohmann::json::parse(readFile(typo_dir / "out" / "report.json"));
    CHECK(refused["captures"].empty());
    CHECK_FALSE(fs::exists(typo_dir / "out" / "calibration.yaml"));
  }
  // --c only with --point; and a calibration without an axis says so.
  const auto bad = runCliUnchecked("locate " + test::shellQuote((out / "calibration.yaml").string()) +
                                   " --robot 0 0 0 --cloud x.pcd --out y.pcd --c 10");
  CHECK(bad.code == 2);
  CHECK_THAT(bad.output, Contains("use it with --point"));
  // The sensor before C sees a point where it is at any C: --seen-c is for a sensor after C.
  const auto seen = runCliUnchecked("locate " + test::shellQuote((out / "calibration.yaml").string()) +
                                    " --robot 0 0 0 --point 1 2 300 --seen-c 90");
  CHECK(seen.code == 2);
  CHECK_THAT(seen.output, Contains("c_axis.sensor: before_c") && Contains("leave out --seen-c"));
}

namespace {

/// The axis's error in the covariance's parameters (calib/c_axis/tool_axis.h: the tilt vector, a
/// along the fit's plane axes, s), in units of that covariance, per dof.
double mahalanobisPerDof(const calib::ToolAxisResult& r, const TruthCAxis& truth) {
  auto tiltVector = [](const Eigen::Vector3d& u) {
    const Eigen::Vector3d lean = Eigen::Vector3d::UnitZ().cross(u);
    return Eigen::Vector3d(lean.normalized() * std::asin(std::min(1.0, lean.norm())));
  };
  const Eigen::Vector3d t_fit = tiltVector(r.direction_base), t_true = tiltVector(truth.direction);
  const Eigen::Matrix3d basis = Eigen::AngleAxisd(t_fit.norm(), t_fit.normalized()).toRotationMatrix();
  const Eigen::Vector3d da = -(r.offset_mm - truth.tcp_offset_mm);
  Eigen::Matrix<double, 5, 1> e;
  e << t_fit.x() - t_true.x(), t_fit.y() - t_true.y(), da.dot(basis.col(0)), da.dot(basis.col(1)),
      r.encoder_scale - truth.encoder_scale;
  return e.dot(r.covariance.ldlt().solve(e)) / 5.0;
}

}  // namespace

TEST_CASE("c axis accuracy: on rendered cells the axis covers its error and comes within 1.25x an oracle, "
          "the checks at random C angles as without an axis",
          "[accuracy][c_axis]") {
  // docs/accuracy.md, "The C axis that turns the tool only": 20 cells (seeds 1-20) of the demo
  // preset at 400 x 320 px, 3 captures, 4 contacts (the first touched at 0, 60, ..., 300 deg), 6
  // checks at random C angles; the axis tilted (0.4, -0.2) deg, the TCP (30, 12) mm off it,
  // encoder scale 1; the contact noise 0.05 mm (the preset's) against the solve's prior 0.03.
  // Each calibrated by runCalibration; the oracle fits the same touches with the touched
  // marker's true position held. Held-out: 20 touches of that marker per cell at random C angles
  // (the preset's touch noise), the controller's position each predicts against the one touched;
  // printed also against the true position (no touch noise). The same cells without the C axis
  // give the translation-only solve's check coverage to compare with: the checks at random C
  // angles, corrected by the axis with its error in their expected one, are neither more nor less
  // confident than those (within 0.75-1.33 of their ratio).
  double mahalanobis = 0.0, ours_sq = 0.0, oracle_sq = 0.0, with_sq = 0.0, without_sq = 0.0;
  double ours_model_sq = 0.0, oracle_model_sq = 0.0;
  int cells = 0, held = 0, checks_with = 0, checks_without = 0;
  std::mt19937_64 angles(29);
  std::uniform_real_distribution<double> any(-180.0, 180.0);
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    SimulatorOptions o = simulatorPreset("demo");
    o.seed = seed;
    o.width_px = 400;
    o.height_px = 320;
    o.clutter_count = 0;
    o.check_count = 6;
    o.c_offset_mm = Eigen::Vector3d(30.0, 12.0, 0.0);
    o.c_tilt_deg = Eigen::Vector2d(0.4, -0.2);
    for (const bool c_axis : {true, false}) {
      o.c_axis = c_axis;
      const auto dir = test::scratchDir("c_axis_accuracy_" + std::to_string(seed) + (c_axis ? "_c" : ""));
      const SimulationResult sim = simulateDataset(o, dir);
      const CalibrationRun run = runCalibration(sim.dataset, PipelineConfig{});
      INFO("seed " << seed << (c_axis ? " with" : " without") << " the C axis: " << run.error);
      REQUIRE(run.ok);
      for (const auto& c : run.calibration()->checks) {
        const double r = c.error_norm_mm / c.expected_error_mm;
        (c_axis ? with_sq : without_sq) += r * r;
        ++(c_axis ? checks_with : checks_without);
      }
      if (!c_axis) continue;
      REQUIRE(run.c_axis);
      REQUIRE(run.c_axis->ok());
      const calib::ToolAxisResult& a = *run.c_axis;
      mahalanobis += mahalanobisPerDof(a, *sim.truth.c_axis);
      // The oracle: the first contact's touches with its marker's true position.
      const Eigen::Vector3d q_true = sim.truth.contacts.front().base_true_mm;
      const int marker = sim.dataset.board.index(sim.dataset.contacts.front().marker);
      std::vector<calib::CAxisTouch> touches;
      for (const auto& t : sim.dataset.contacts) {
        if (sim.dataset.board.index(t.marker) == marker) touches.push_back({marker, t.base_mm, *t.c_deg});
      }
      calib::ToolAxisOptions oracle_options;
      oracle_options.known_marker_base_mm = {{marker, q_true}};
      const calib::ToolAxisResult oracle = calib::solveToolAxis(touches, oracle_options);
      REQUIRE(oracle.ok());
      std::normal_distribution<double> touch_noise(0.0, o.contact_noise_mm);
      for (int h = 0; h < 20; ++h) {
        const double c = any(angles);
        const Eigen::Vector3d truth = q_true - sim.truth.c_axis->tcpOffsetAt(c);
        const Eigen::Vector3d touched =
            truth + Eigen::Vector3d(touch_noise(angles), touch_noise(angles), touch_noise(angles));
        const Eigen::Vector3d ours = a.robotFor(a.marker_base_mm.front(), c);
        const Eigen::Vector3d theirs = oracle.robotFor(q_true, c);
        ours_sq += (ours - touched).squaredNorm();
        oracle_sq += (theirs - touched).squaredNorm();
        ours_model_sq += (ours - truth).squaredNorm();
        oracle_model_sq += (theirs - truth).squaredNorm();
        ++held;
      }
      ++cells;
    }
  }
  const double rms = std::sqrt(mahalanobis / cells);
  const double ours = std::sqrt(ours_sq / held), oracle = std::sqrt(oracle_sq / held);
  const double with = std::sqrt(with_sq / checks_with), without = std::sqrt(without_sq / checks_without);
  std::ostringstream table;
  const double model = std::sqrt(ours_model_sq / held), oracle_model = std::sqrt(oracle_model_sq / held);
  table << "C axis on " << cells << " rendered cells: RMS Mahalanobis per dof " << rms << "; held-out touches RMS "
        << ours << " mm (oracle " << oracle << ", ratio " << ours / oracle << "); against the true TCP positions "
        << model << " mm (oracle " << oracle_model << ", ratio " << model / oracle_model
        << "); checks' error over their expected, RMS "
        << with << " with the C axis (" << checks_with << " checks at random angles), " << without << " without ("
        << checks_without << ")";
  INFO(table.str());
  if (std::getenv("GANTRYCAL_PRINT_FIGURES")) std::printf("%s\n", table.str().c_str());
  CHECK(rms > 0.75);
  CHECK(rms < 1.33);
  CHECK(ours / oracle <= 1.25);
  CHECK(with < 1.33 * without);
  CHECK(with > 0.75 * without);
}

namespace {

/// A 3 x 3 grid of markers 40 mm apart, 400 mm in front of the sensor.
SeenMarkers gridSeen() {
  SeenMarkers s;
  for (int i = 0; i < 9; ++i) {
    s.ids.push_back(i);
    s.sensor_mm.emplace_back(-40.0 + 40.0 * (i % 3), -40.0 + 40.0 * (i / 3), 400.0);
  }
  return s;
}

SeenMarkers transformed(const SeenMarkers& s, const Eigen::Matrix3d& r, const Eigen::Vector3d& t) {
  SeenMarkers out = s;
  for (auto& p : out.sensor_mm) p = r * p + t;
  return out;
}

}  // namespace

TEST_CASE("c axis: two captures at one stop and two C angles tell where the sensor sits, and refuse a wrong "
          "declaration",
          "[c_axis][runner]") {
  const std::string touches = "contacts:\n  - {marker: [0, 0], base: [300, 400, 4], c_deg: 0}\n";
  auto dataset = [&](const std::string& sensor, double c_b) {
    return parseDataset("format: gantrycal-dataset/1\nc_axis: {sensor: " + sensor +
                            "}\nboard: {pattern: chessboard, rows: 7, cols: 9, spacing: 15.0}\ncaptures:\n"
                            "  - {id: origin, cloud: a.pcd, robot: [270, 370, 347], c_deg: 0}\n"
                            "  - {id: turned, cloud: b.pcd, robot: [270, 370, 347], c_deg: " + std::to_string(c_b) +
                            "}\n  - {id: x, cloud: c.pcd, robot: [330, 370, 347], c_deg: 0}\n"
                            "  - {id: y, cloud: d.pcd, robot: [270, 430, 347], c_deg: 0}\n" + touches,
                        "/cell/dataset.yaml");
  };
  const SeenMarkers a = gridSeen();
  // The sensor before C: the board where it was (the sensor's noise only).
  const SeenMarkers still = transformed(a, Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.05, -0.03, 0.02));
  // After C, turned by 90 deg about an axis 30 mm beside the optical axis, near the view's z.
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(M_PI / 2.0, Eigen::Vector3d(0.01, 0.0, 1.0).normalized()).toRotationMatrix();
  const Eigen::Vector3d centre(30.0, 0.0, 0.0);
  const SeenMarkers turned = transformed(a, turn, centre - turn * centre);
  const SeenMarkers x = transformed(a, Eigen::Matrix3d::Identity(), Eigen::Vector3d(-60, 0, 0));
  const SeenMarkers y = transformed(a, Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, -60, 0));

  const CAxisMountEvidence before = checkCAxisMounting(dataset("auto", 90.0), {a, still, x, y});
  CHECK(before.refusal.empty());
  REQUIRE(before.seen);
  CHECK(*before.seen == CAxisSensor::before_c);
  CHECK_THAT(before.evidence, Contains("captures 'origin' and 'turned' (one robot position, C = 0 and 90 deg) see the "
                                       "board in one place"));
  const CAxisMountEvidence after = checkCAxisMounting(dataset("auto", 90.0), {a, turned, x, y});
  REQUIRE(after.seen);
  CHECK(*after.seen == CAxisSensor::after_c);
  CHECK_THAT(after.evidence, Contains("turned by 90.0 deg: the sensor turns with C"));
  // A declaration the data contradict: named, with the key to set.
  const CAxisMountEvidence wrong = checkCAxisMounting(dataset("before_c", 90.0), {a, turned, x, y});
  CHECK(wrong.refusal == "c_axis_mounting");
  CHECK_THAT(wrong.error, Contains("/cell/dataset.yaml:2: 'c_axis.sensor': says before_c, but captures 'origin' and "
                                   "'turned'") && Contains("set sensor: after_c"));
  const CAxisMountEvidence wrong_after = checkCAxisMounting(dataset("after_c", 90.0), {a, still, x, y});
  CHECK(wrong_after.refusal == "c_axis_mounting");
  CHECK_THAT(wrong_after.error, Contains("says after_c") && Contains("set sensor: before_c"));
  CHECK(checkCAxisMounting(dataset("before_c", 90.0), {a, still, x, y}).refusal.empty());
  // The board moved between them: neither.
  const SeenMarkers moved = transformed(a, Eigen::Matrix3d::Identity(), Eigen::Vector3d(5.0, 0.0, 0.0));
  const CAxisMountEvidence neither = checkCAxisMounting(dataset("before_c", 90.0), {a, moved, x, y});
  CHECK(neither.refusal == "c_axis_mounting");
  CHECK_THAT(neither.error, Contains("5.00 mm RMS apart") && Contains("moved between them"));
  // C angles 3 deg apart (or 360 apart) tell nothing: auto cannot decide.
  for (const double c : {3.0, 360.0}) {
    const CAxisMountEvidence none = checkCAxisMounting(dataset("auto", c), {a, still, x, y});
    CHECK(none.refusal == "c_axis_mounting");
    CHECK_THAT(none.error, Contains("auto tells where the sensor sits") && Contains("no two captures are"));
    CHECK(checkCAxisMounting(dataset("before_c", c), {a, moved, x, y}).refusal.empty());
    CHECK(mountingPairs(dataset("auto", c)).empty());
  }
  // A pair at one stop whose second capture sees 3 markers: named, not said to be missing.
  CHECK(mountingPairs(dataset("auto", 90.0)) == std::vector<std::pair<int, int>>{{0, 1}});
  SeenMarkers few = still;
  few.ids.resize(3);
  few.sensor_mm.resize(3);
  const CAxisMountEvidence unseen = checkCAxisMounting(dataset("auto", 90.0), {a, few, x, y});
  CHECK(unseen.refusal == "c_axis_mounting");
  CHECK_FALSE(unseen.seen);
  CHECK_THAT(unseen.error, Contains("no such pair shares 4 markers with depth (captures 'origin' and 'turned', C = 0 "
                                    "and 90 deg)") &&
                               Contains("with a grid board and a sensor turning with C, also a second robot position moved in X or Y"));
}

TEST_CASE("cli c axis: a controller counting its axes its own way gets the C axis in its own numbers",
          "[cli][c_axis][robot_axes]") {
  // The same kind of cell written for a left-handed controller whose Y counts the other way: the
  // robot positions and touches in its numbers, c_deg as ever counter-clockwise about base +Z.
  SimulatorOptions o = simulatorPreset("demo");
  o.seed = 41;
  o.width_px = 400;
  o.height_px = 320;
  o.clutter_count = 0;
  o.check_count = 6;
  o.c_axis = true;
  o.c_offset_mm = Eigen::Vector3d(-18.0, 26.0, 0.0);
  const auto dir = test::scratchDir("cli_c_axis_robot_axes");
  const SimulationResult sim = simulateDataset(o, dir);
  Dataset ds = sim.dataset;
  const auto axes = calib::parseRobotAxes({"x", "-y", "z"});
  REQUIRE(axes);
  ds.robot_axes = *axes;
  ds.robot_axes_given = true;
  saveDataset(ds, dir / "dataset.yaml");
  const auto out = dir / "out";
  const auto r = runCli("calibrate " + test::shellQuote(dir.string()) + " --out " + test::shellQuote(out.string()));
  CHECK_THAT(r.output, Contains("verdict: PASS") && Contains("in the controller's axes"));
  const CalibrationFile c = loadCalibrationFile(out / "calibration.yaml");
  REQUIRE(c.c_axis);
  // The axis in the right-handed base, as the truth has it.
  CHECK((c.c_axis->offset_mm - sim.truth.c_axis->tcp_offset_mm).norm() < 3.0 * 1.5 * c.c_axis->offset_sigma_mm);
  checkLocateAtC(out / "calibration.yaml", sim.truth, *axes);
}

TEST_CASE("cli c axis: sensor auto is told by a capture repeated at another C angle", "[cli][c_axis]") {
  // Two renderings of one cell (seeds 31 and 32): the second's origin capture is the first's
  // origin seen again, its noise its own, as the sensor before C sees it after C turned 90 deg.
  SimulatorOptions o = simulatorPreset("demo");
  o.width_px = 400;
  o.height_px = 320;
  o.clutter_count = 0;
  o.check_count = 4;
  o.c_axis = true;
  o.seed = 31;
  const auto dir = test::scratchDir("cli_c_axis_auto");
  const SimulationResult sim = simulateDataset(o, dir);
  o.seed = 32;
  const SimulationResult again = simulateDataset(o, dir / "again");
  Dataset ds = sim.dataset;
  ds.c_axis->automatic = true;
  CaptureSpec repeat = again.dataset.captures.front();
  repeat.id = "origin_c90";
  repeat.c_deg = 90.0;
  repeat.robot_mm = ds.captures.front().robot_mm;
  ds.captures.push_back(repeat);
  saveDataset(ds, dir / "dataset.yaml");
  CHECK_THAT(readFile(dir / "dataset.yaml"), Contains("c_axis: {sensor: auto}") && Contains("c_deg: 90"));
  const auto r = runCli("calibrate " + test::shellQuote(dir.string()) + " --out " + test::shellQuote((dir / "out").string()));
  CHECK_THAT(r.output, Contains("c_axis: sensor auto is before_c: captures 'origin' and 'origin_c90' (one robot "
                                "position, C = 0 and 90 deg) see the board in one place"));
  CHECK_THAT(r.output, Contains("C axis: tilt"));
  // Declared after_c, the same data are refused with what they show.
  ds.c_axis->automatic = false;
  ds.c_axis->sensor = CAxisSensor::after_c;
  for (auto& c : ds.captures) c.c_deg = c.c_deg.value_or(0.0);
  saveDataset(ds, dir / "dataset.yaml");
  const auto bad = runCliUnchecked("calibrate " + test::shellQuote(dir.string()) + " --out " +
                                   test::shellQuote((dir / "out2").string()));
  CHECK(bad.code == 2);
  CHECK_THAT(bad.output, Contains("says after_c, but captures 'origin' and 'origin_c90'") &&
                             Contains("code: c_axis_mounting"));
}

TEST_CASE("c axis after C accuracy: on rendered cells the solve finds the sensor's pose and the axis, its 1 sigma "
          "covering the error",
          "[accuracy][c_axis]") {
  // docs/accuracy.md, "The sensor that turns with the tool": 6 cells (seeds 1-6) of the demo
  // preset with a ChArUco board (its ids hold whatever way the view turns), the sensor after C:
  // the origin and the two moves at C = 0, the origin and the first move again at 90, 180 and 270
  // deg (the robot moved to keep the sensor over the board), the axis tilted (0.3, -0.2) deg, the
  // TCP (20, -8) mm off it, the encoder reading 0.2 % more than the axis turns. The capture stages
  // as `calibrate` runs them, then calib::solveSensorAfterC on their markers (the problem and the
  // pipeline's priors as `calibrate` makes them); against truth.yaml.
  double pose_m2 = 0.0, axis_m2 = 0.0, t_sq = 0.0, tilt_sq = 0.0;
  int cells = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    SimulatorOptions o = simulatorPreset("demo");
    o.seed = seed;
    o.clutter_count = 0;
    o.check_count = 4;
    o.board.pattern = calib::Pattern::charuco;
    o.c_axis = true;
    o.c_sensor_after = true;
    o.c_offset_mm = Eigen::Vector3d(20.0, -8.0, 0.0);
    o.c_tilt_deg = Eigen::Vector2d(0.3, -0.2);
    o.c_encoder_scale = 1.0 / 1.002;
    const auto dir = test::scratchDir("c_axis_after_" + std::to_string(seed));
    const SimulationResult sim = simulateDataset(o, dir);
    const PipelineConfig config;
    const std::vector<CaptureResult> captures = runCaptureStages(sim.dataset, config);
    for (const auto& c : captures) REQUIRE(c.ok);
    const calib::SensorAfterCProblem problem = makeSensorAfterCProblem(sim.dataset, captures);
    REQUIRE(problem.hand_eye.contacts.size() == problem.contact_c_deg.size());
    REQUIRE(problem.capture_c_deg.size() == sim.dataset.captures.size());
    const calib::SensorAfterCResult r = calib::solveSensorAfterC(problem, makeSensorAfterCOptions(config));
    INFO("seed " << seed << ": " << r.message);
    REQUIRE(r.ok());
    ++cells;
    Eigen::Matrix<double, 6, 1> e;
    const Eigen::AngleAxisd turn(r.rotation * sim.truth.tool_R_sensor.transpose());
    e.head<3>() = turn.angle() * turn.axis();
    e.tail<3>() = r.translation_mm - sim.truth.tool_t_sensor_mm;
    pose_m2 += e.dot(r.uncertainty->covariance.ldlt().solve(e)) / 6.0;
    t_sq += e.tail<3>().squaredNorm();
    const TruthCAxis& axis = *sim.truth.c_axis;
    const double tilt_error_deg =
        std::acos(std::clamp(r.axis.direction_base.dot(axis.direction), -1.0, 1.0)) * 180.0 / 3.14159265358979323846;
    tilt_sq += tilt_error_deg * tilt_error_deg;
    const double scale_z = (r.axis.encoder_scale - axis.encoder_scale) / r.axis.encoder_scale_sigma;
    const double offset_z2 =
        (r.axis.offset_mm - axis.tcp_offset_mm).squaredNorm() / std::pow(r.axis.offset_sigma_mm, 2);
    const double tilt_z2 = std::pow(tilt_error_deg / r.axis.tilt_sigma_deg, 2);
    axis_m2 += (scale_z * scale_z + offset_z2 + tilt_z2) / 5.0;
    CHECK(r.check_gate);
    CHECK(r.check_gate->pass());
  }
  const double pose_rms = std::sqrt(pose_m2 / cells), axis_rms = std::sqrt(axis_m2 / cells);
  if (std::getenv("GANTRYCAL_PRINT_FIGURES")) {
    std::printf("sensor after C on %d rendered cells: RMS error translation %.4f mm, tilt %.4f deg; Mahalanobis per "
                "dof (theta, t) %.3f, axis %.3f\n",
                cells, std::sqrt(t_sq / cells), std::sqrt(tilt_sq / cells), pose_rms, axis_rms);
  }
  CHECK(pose_rms < 1.6);
  CHECK(axis_rms < 1.6);
}

TEST_CASE("c axis after C: the simulator turns the sensor with the tool, as the solve's model has it, and its truth "
          "reads back", "[c_axis]") {
  SimulatorOptions o = simulatorPreset("demo");
  o.width_px = 400;
  o.height_px = 320;
  o.clutter_count = 0;
  o.check_count = 2;
  o.c_axis = true;
  o.c_sensor_after = true;
  o.c_capture_angles_deg = {60.0, 150.0};
  o.c_offset_mm = Eigen::Vector3d(20.0, -8.0, 0.0);
  o.c_tilt_deg = Eigen::Vector2d(0.3, -0.2);
  o.c_encoder_scale = 1.001;
  const auto dir = test::scratchDir("c_axis_after_sim");
  const SimulationResult sim = simulateDataset(o, dir);
  // The origin and the two moves at C = 0, the origin and the first move at 60 and 150.
  std::vector<double> angles;
  for (const auto& c : sim.dataset.captures) angles.push_back(c.c_deg.value_or(-1.0));
  CHECK(angles == std::vector<double>{0, 0, 0, 60, 60, 150, 150});
  REQUIRE(sim.dataset.c_axis);
  CHECK(sim.dataset.c_axis->sensor == CAxisSensor::after_c);
  // Every marker where calib/c_axis/sensor_after_c.h (1) puts it: p + a + Rot (R x + t - a).
  const TruthCAxis& axis = *sim.truth.c_axis;
  CHECK(axis.sensor_after);
  const Eigen::Vector3d a = -axis.tcp_offset_mm;
  for (const auto& c : sim.truth.captures) {
    REQUIRE(c.c_deg);
    const Eigen::Matrix3d turn = axis.turnAt(*c.c_deg);
    for (const auto& m : c.markers) {
      const Eigen::Vector3d base =
          c.robot_true_mm + a + turn * (sim.truth.tool_R_sensor * m.sensor_mm + sim.truth.tool_t_sensor_mm - a);
      const auto it = std::find_if(sim.truth.markers_base_mm.begin(), sim.truth.markers_base_mm.end(),
                                   [&](const auto& mb) { return mb.first == m.marker; });
      REQUIRE(it != sim.truth.markers_base_mm.end());
      CHECK((base - it->second).norm() < 1e-6);
    }
  }
  // The sensor kept over the board: its origin where it is at C = 0 at that stop (to the robot's noise).
  const Eigen::Vector3d origin0 = sim.truth.captures[0].robot_reported_mm + sim.truth.tool_t_sensor_mm;
  const Eigen::Vector3d origin60 = sim.truth.captures[3].robot_reported_mm + a +
                                   axis.turnAt(60.0) * (sim.truth.tool_t_sensor_mm - a);
  CHECK((origin60 - origin0).norm() < 1e-6);
  // truth.yaml reads back with the options that made it.
  const Truth back = loadTruth(dir);
  REQUIRE(back.c_axis);
  CHECK(back.c_axis->sensor_after);
  CHECK(back.captures[5].c_deg == Approx(150.0));
  CHECK(back.options.c_sensor_after);
  CHECK(back.options.c_capture_angles_deg == std::vector<double>{60.0, 150.0});
}

TEST_CASE("cli c axis after C: calibrate a sensor that turns with the tool, locate what it saw at its C angle, and "
          "refuse what cannot be calibrated", "[cli][c_axis]") {
  const auto dir = test::scratchDir("cli_c_axis_after");
  SimulatorOptions o = simulatorPreset("demo");
  o.seed = 31;
  o.width_px = 400;
  o.height_px = 320;
  o.clutter_count = 0;
  o.check_count = 4;
  o.board.pattern = calib::Pattern::charuco;
  o.c_axis = true;
  o.c_sensor_after = true;
  o.c_offset_mm = Eigen::Vector3d(20.0, -8.0, 0.0);
  o.c_tilt_deg = Eigen::Vector2d(0.3, -0.2);
  o.c_encoder_scale = 1.002;
  simulateDataset(o, dir);
  const Truth truth = loadTruth(dir);
  REQUIRE(truth.c_axis);
  const auto v = runCli("validate " + test::shellQuote(dir.string()));
  CHECK_THAT(v.output, Contains("C axis: sensor after_c; the contacts at 6 C angles, the captures at 4"));

  const auto out = dir / "out";
  const auto r = runCli("calibrate " + test::shellQuote(dir.string()) + " --out " + test::shellQuote(out.string()));
  CHECK_THAT(r.output, Contains("verdict: PASS") && Contains("C axis (the sensor turns with the tool") &&
                           Contains("captures at 4 angles"));
  // The encoder's 0.2 % is beyond its noise: said.
  CHECK_THAT(r.output, Contains("warning: the C encoder reads 0.20 % less than the sensor saw C turn"));
  const std::string yaml = readFile(out / "calibration.yaml");
  CHECK_THAT(yaml, Contains("format: gantrycal-calibration/2") && Contains("sensor: after_c"));
  const CalibrationFile c = loadCalibrationFile(out / "calibration.yaml");
  REQUIRE(c.c_axis);
  CHECK(c.c_sensor_after);
  // tool_T_sensor at C = 0 and the axis against the truth, within 3.5 of their own sigma.
  REQUIRE(c.translation_sigma_mm);
  const Eigen::Vector3d dt = c.target_T_sensor.translation_mm - truth.tool_t_sensor_mm;
  for (int i = 0; i < 3; ++i) CHECK(std::abs(dt(i)) < 3.5 * (*c.translation_sigma_mm)(i));
  const calib::ToolAxisResult& a = *c.c_axis;
  CHECK(std::abs(a.encoder_scale - truth.c_axis->encoder_scale) < 3.5 * a.encoder_scale_sigma);
  CHECK(std::abs(a.radius_mm - truth.c_axis->tcp_offset_mm.norm()) < 3.5 * a.radius_sigma_mm);
  const double tilt_error_deg = std::acos(std::min(1.0, a.direction_base.dot(truth.c_axis->direction))) * 180.0 / M_PI;
  CHECK(tilt_error_deg < 3.5 * 1.5 * a.tilt_sigma_deg);

  const nlohmann::json report = nlohmann::json::parse(readFile(out / "report.json"));
  CHECK(report["solve"]["method"] == "sensor_after_c");
  CHECK(report["c_axis"]["sensor"] == "after_c");
  CHECK(report["c_axis"]["status"] == "ok");
  CHECK(report["c_axis"]["translation_fixed"] == true);
  REQUIRE(report["c_axis"]["encoder"].size() == 4);
  CHECK(report["c_axis"]["encoder"][1]["c_deg"] == 90.0);
  CHECK(report["c_axis"]["encoder"][1]["captures"] == nlohmann::json::array({"c90", "c90_x"}));
  // What the encoder reads 90, the axis turns 90 x 1.002: the sensor saw it.
  CHECK(report["c_axis"]["encoder"][1]["seen_turn_deg"].get<double>() == Approx(90.18).margin(0.03));
  CHECK(report["c_axis"]["sensor_radius_mm"].get<double>() > 10.0);
  const std::string html = readFile(out / "report.html");
  CHECK_THAT(html, Contains("<section id='c-axis'><h2>C axis</h2><p>The sensor turns with the tool") &&
                       Contains("sensor's radius") && Contains("<th>turn seen</th>"));

  // locate --seen-c, as an integrator uses it: markers as the sensor saw them at C = 180 (their
  // true sensor positions), in base against the truth, within the 1 sigma printed.
  const TruthCapture& turned = truth.captures[5];
  REQUIRE(turned.c_deg);
  CHECK(*turned.c_deg == 180.0);
  const std::string calibration = test::shellQuote((out / "calibration.yaml").string());
  for (const std::size_t m : {std::size_t{3}, std::size_t{17}, std::size_t{30}}) {
    const Eigen::Vector3d& p = turned.markers[m].sensor_mm;
    const Eigen::Vector3d& robot = turned.robot_reported_mm;
    const auto l = runCli(fmt::format("locate {} --robot {} {} {} --point {} {} {} --seen-c {}", calibration, robot.x(),
                                      robot.y(), robot.z(), p.x(), p.y(), p.z(), *turned.c_deg));
    const Eigen::Vector3d printed = bracketed(l.output, "base: ");
    const Eigen::Vector3d sigma = bracketed(l.output, "sigma: ");
    const Eigen::Vector3d expected = truth.markers_base_mm[m].second;
    INFO("marker " << m << ": " << l.output);
    for (int i = 0; i < 3; ++i) CHECK(std::abs(printed(i) - expected(i)) < 3.5 * sigma(i) + 0.02);
  }
  REQUIRE(c.c_joint_covariance);
  {
    // --c after --seen-c: the controller's position for the TCP on the point at another angle,
    // its 1 sigma the joint one (the TCP's offset and the turned point share the axis's error).
    const Eigen::Vector3d& p = turned.markers[17].sensor_mm;
    const Eigen::Vector3d& robot = turned.robot_reported_mm;
    const auto l = runCli(fmt::format("locate {} --robot {} {} {} --point {} {} {} --seen-c 180 --c 45", calibration,
                                      robot.x(), robot.y(), robot.z(), p.x(), p.y(), p.z()));
    const std::string head = "robot for the TCP on it at C = 45 deg: ";
    const Eigen::Vector3d printed = bracketed(l.output, head);
    const Eigen::Vector3d sigma = bracketed(l.output.substr(l.output.find(head)), "sigma: ");
    const Eigen::Vector3d expected = truth.markers_base_mm[17].second - truth.c_axis->tcpOffsetAt(45.0);
    INFO(l.output);
    CHECK_THAT(l.output, Contains("the calibration's and the C axis's, jointly"));
    for (int i = 0; i < 3; ++i) CHECK(std::abs(printed(i) - expected(i)) < 3.5 * sigma(i) + 0.02);
  }
  // Without the C angle it was seen at, no answer.
  const auto unseen = runCliUnchecked("locate " + calibration + " --robot 0 0 0 --point 1 2 300");
  CHECK(unseen.code == 2);
  CHECK_THAT(unseen.output, Contains("the sensor turns with the C axis") && Contains("--seen-c DEG"));
  // The exports hold tool_T_sensor in the tool frame that turns with C, and say so.
  const auto tf2 = runCli("export " + calibration + " --format tf2");
  CHECK_THAT(tf2.output, Contains("static_transform_publisher") && Contains("the sensor turns with the tool about it") &&
                             Contains("locate --seen-c DEG"));

  // A capture's C angle typed wrong is named, with what to check.
  {
    Dataset typo = loadDataset(dir);
    typo.captures[6].c_deg = 183.0;  // captured at 180
    const auto typo_dir = dir / "typo";
    fs::create_directories(typo_dir);
    saveDataset(typo, typo_dir / "dataset.yaml");
    const auto t = runCliUnchecked("calibrate " + test::shellQuote(typo_dir.string()) + " --out " +
                                   test::shellQuote((typo_dir / "out").string()));
    CHECK(t.code == 1);
    CHECK_THAT(t.output, Contains("capture 'c180_x' (C 183.00 deg") && Contains("Check its C angle") &&
                             Contains("code: inconsistent_moves"));
    CHECK_FALSE(fs::exists(typo_dir / "out" / "calibration.yaml"));
  }
  // Two captures at C = 0 only: no angle's moves give the rotation; validate says so first.
  {
    Dataset two = loadDataset(dir);
    REQUIRE(two.captures[2].id == "y");
    two.captures.erase(two.captures.begin() + 2);
    const auto two_dir = dir / "two";
    fs::create_directories(two_dir);
    saveDataset(two, two_dir / "dataset.yaml");
    const auto w = runCli("validate " + test::shellQuote(two_dir.string()));
    CHECK_THAT(w.output, Contains("warning: calibrate refuses this dataset: no C angle has captures at three robot "
                                  "positions or more off one line") &&
                             Contains("code: degenerate_motion"));
    const auto t = runCliUnchecked("calibrate " + test::shellQuote(two_dir.string()) + " --out " +
                                   test::shellQuote((two_dir / "out").string()));
    CHECK(t.code == 1);
    CHECK_THAT(t.output, Contains("no C angle has captures moved in two non-parallel directions") &&
                             Contains("code: degenerate_motion"));
  }
  // Declared before C, the same captures show the sensor turning: refused with what they show.
  {
    Dataset before = loadDataset(dir);
    before.c_axis->sensor = CAxisSensor::before_c;
    const auto before_dir = dir / "before";
    fs::create_directories(before_dir);
    saveDataset(before, before_dir / "dataset.yaml");
    const auto b = runCliUnchecked("calibrate " + test::shellQuote(before_dir.string()) + " --out " +
                                   test::shellQuote((before_dir / "out").string()));
    CHECK(b.code == 2);
    CHECK_THAT(b.output, Contains("code: c_axis_mounting") && Contains("set sensor: after_c"));
  }
}

TEST_CASE("cli c axis after C: a chessboard seen turned is numbered from the moves at each angle, an angle "
          "without a move and an asymmetric grid are refused with what to do", "[cli][c_axis]") {
  const auto dir = test::scratchDir("cli_c_axis_after_grid");
  runCli("simulate " + test::shellQuote(dir.string()) +
         " --preset demo --width 400 --height 320 --clutter 0 --checks 6 --c-axis after_c --c-tilt 0.3,-0.2 --rows 6");
  // 6 x 9 inner corners, rows + cols odd: the square outside [0, 0] also checks the renumbering.
  CHECK_THAT(readFile(dir / "dataset.yaml"), Contains("c_axis: {sensor: after_c}") && Contains("pattern: chessboard") &&
                                                 Contains("rows: 6"));
  const Truth truth = loadTruth(dir);
  const auto v = runCli("validate " + test::shellQuote(dir.string()));
  CHECK_THAT(v.output, !Contains("calibrate refuses"));
  const auto r = runCli("calibrate " + test::shellQuote(dir.string()) + " --out " + test::shellQuote((dir / "out").string()));
  CHECK_THAT(r.output, Contains("verdict: PASS") && Contains("captures at 4 angles"));
  const CalibrationFile c = loadCalibrationFile(dir / "out" / "calibration.yaml");
  REQUIRE(c.translation_sigma_mm);
  const Eigen::Vector3d dt = c.target_T_sensor.translation_mm - truth.tool_t_sensor_mm;
  for (int i = 0; i < 3; ++i) CHECK(std::abs(dt(i)) < 3.5 * (*c.translation_sigma_mm)(i));
  // Each capture's renumbering, as the moves at its angle told it: at 90 and 270 deg the 7 x 9
  // board reads as 9 x 7 (a quarter turn) and is numbered as turned (setTurnedViews), which is
  // the reference's turned by 0 or 180 deg.
  const nlohmann::json report = nlohmann::json::parse(readFile(dir / "out" / "report.json"));
  std::map<std::string, int> turn;
  for (const auto& cap : report["captures"]) turn[cap["id"].get<std::string>()] = cap["numbering_turn_deg"].get<int>();
  for (const char* id : {"origin", "x", "y", "c90", "c90_x", "c180", "c180_x", "c270", "c270_x"}) REQUIRE(turn.count(id));
  CHECK(turn["origin"] == 0);
  CHECK(turn["x"] == 0);
  for (const auto& [id, deg] : turn) CHECK((deg == 0 || deg == 180));
  CHECK(turn["c90"] == turn["c90_x"]);
  CHECK(turn["c180"] == 180);  // the view half a turn round, numbered top-left as seen
  CHECK(turn["c180_x"] == 180);
  CHECK(turn["c270"] == turn["c270_x"]);
  // The markers of a turned capture carry the reference's indices: each seen at C = 180 is where
  // the truth puts the marker of that index, in base (a half turn off would be ~100 mm off).
  const nlohmann::json& c180 = report["captures"][5];
  REQUIRE(c180["id"] == "c180");
  int located = 0;
  for (const auto& m : c180["markers"]) {
    if (!m["used"].get<bool>()) continue;
    const Eigen::Vector3d p(m["sensor"][0].get<double>(), m["sensor"][1].get<double>(), m["sensor"][2].get<double>());
    const LocatedPoint base = locatePoint(c, p, truth.captures[5].robot_reported_mm, Eigen::Matrix3d::Identity(), 180.0);
    for (const auto& [ref, true_mm] : truth.markers_base_mm) {
      if (ref.row != m["marker"][0].get<int>() || ref.col != m["marker"][1].get<int>()) continue;
      CHECK((base.base_mm - true_mm).norm() < 0.3);
      ++located;
    }
  }
  CHECK(located > 20);

  // Without a move at 90 deg: refused, the angle and its capture named, validate warning first.
  {
    Dataset one = loadDataset(dir);
    one.captures.erase(one.captures.begin() + 4);  // c90_x
    const auto one_dir = dir / "one";
    fs::create_directories(one_dir);
    saveDataset(one, one_dir / "dataset.yaml");
    const auto w = runCli("validate " + test::shellQuote(one_dir.string()));
    CHECK_THAT(w.output, Contains("warning: calibrate refuses this dataset: at C 90 deg ('c90') no two captures are 10 mm") &&
                             Contains("code: c_axis_after_c"));
    const auto o = runCliUnchecked("calibrate " + test::shellQuote(one_dir.string()) + " --out " +
                                   test::shellQuote((one_dir / "out").string()));
    CHECK(o.code == 1);
    CHECK_THAT(o.output, Contains("the captures at C 90.00 deg (capture 'c90') have no robot move of 10 mm") &&
                             Contains("a chessboard's corners lie the same way turned 180 deg") &&
                             Contains("code: c_axis_after_c"));
    CHECK_FALSE(fs::exists(one_dir / "out" / "calibration.yaml"));
  }
  // Without the angle at 270 deg, which way C turns rests on the two captures at 90 deg alone,
  // on one line: refused, validate saying so first from the robot positions alone.
  {
    Dataset no270 = loadDataset(dir);
    no270.captures.erase(no270.captures.begin() + 7, no270.captures.begin() + 9);  // c270, c270_x
    REQUIRE(no270.captures.back().id == "c180_x");
    const auto no270_dir = dir / "no270";
    fs::create_directories(no270_dir);
    saveDataset(no270, no270_dir / "dataset.yaml");
    const auto w = runCli("validate " + test::shellQuote(no270_dir.string()));
    CHECK_THAT(w.output, Contains("warning: calibrate refuses this dataset: which way C turns the sensor would rest on "
                                  "the moves at C 90 deg alone ('c90', 'c90_x')") &&
                             Contains("code: c_axis_after_c"));
    const auto o = runCliUnchecked("calibrate " + test::shellQuote(no270_dir.string()) + " --out " +
                                   test::shellQuote((no270_dir / "out").string()));
    CHECK(o.code == 1);
    CHECK_THAT(o.output, Contains("which way C turns the sensor rests on the moves at C 90.00 deg alone") &&
                             Contains("code: c_axis_after_c"));
  }
  // An asymmetric circle grid: refused before the solve, the turned capture's own message after it.
  {
    const auto asym = dir / "asymmetric";
    runCli("simulate " + test::shellQuote(asym.string()) +
           " --preset demo --width 400 --height 320 --clutter 0 --checks 2 --c-axis after_c --c-capture-angle 90 "
           "--pattern asymmetric_circles --rows 4 --cols 7");
    const auto va = runCli("validate " + test::shellQuote(asym.string()));
    CHECK_THAT(va.output, Contains("warning: calibrate refuses this board with a sensor after C") &&
                              Contains("code: c_axis_after_c"));
    const auto ra = runCliUnchecked("calibrate " + test::shellQuote(asym.string()) + " --out " +
                                    test::shellQuote((asym / "out").string()));
    CHECK(ra.code == 1);
    CHECK_THAT(ra.output, Contains("code: c_axis_after_c") && Contains("an asymmetric circle grid (4 x 7") &&
                              Contains("declare sensor: before_c (capture 'c90' at C 90 deg: MarkerExtraction"));
    const nlohmann::json refused = nlohmann::json::parse(readFile(asym / "out" / "report.json"));
    CHECK(refused["refusal"]["code"] == "c_axis_after_c");
  }
  // Eye to hand has no sensor on the head to turn.
  const auto fixed = runCliUnchecked("simulate " + test::shellQuote((dir / "fixed").string()) +
                                     " --preset demo --mounting eye_to_hand --c-axis after_c");
  CHECK(fixed.code == 2);
  CHECK_THAT(fixed.output, Contains("--c-axis after_c turns a sensor on the head"));
  const auto stray = runCliUnchecked("simulate " + test::shellQuote((dir / "stray").string()) +
                                     " --preset demo --c-capture-angle 45");
  CHECK(stray.code == 2);
  CHECK_THAT(stray.output, Contains("--c-capture-angle needs --c-axis after_c"));
}

TEST_CASE("cli c axis: sensor auto tells a turning sensor from a capture repeated at one stop, and numbers a "
          "chessboard seen a quarter turned as declared after C does",
          "[cli][c_axis]") {
  // A 6 x 9 chessboard after C: at 90 and 270 deg it reads as 9 x 7, which auto once refused as
  // rows and columns swapped. The origin is captured again at C = 20 deg without moving the robot.
  const auto dir = test::scratchDir("cli_c_axis_auto_grid");
  runCli("simulate " + test::shellQuote(dir.string()) +
         " --preset demo --width 400 --height 320 --clutter 0 --checks 4 --c-axis after_c --rows 6 --c-tilt 0.3,-0.2"
         " --c-capture-angle 20 --c-capture-angle 90 --c-capture-angle 180 --c-capture-angle 270 --c-still-angle 20");
  Dataset ds = loadDataset(dir);
  REQUIRE(ds.captures.back().id == "c20_still");
  CHECK((ds.captures.back().robot_mm - ds.captures.front().robot_mm).norm() < 1e-9);
  CHECK(ds.captures.back().c_deg == 20.0);
  const auto declared = runCli("calibrate " + test::shellQuote(dir.string()) + " --out " +
                               test::shellQuote((dir / "declared").string()));
  CHECK_THAT(declared.output, Contains("verdict: PASS"));
  ds.c_axis->automatic = true;
  saveDataset(ds, dir / "dataset.yaml");
  REQUIRE_THAT(readFile(dir / "dataset.yaml"), Contains("c_axis: {sensor: auto}"));
  const auto v = runCli("validate " + test::shellQuote(dir.string()));
  CHECK_THAT(v.output, !Contains("calibrate refuses"));
  const auto r = runCli("calibrate " + test::shellQuote(dir.string()) + " --out " + test::shellQuote((dir / "auto").string()));
  CHECK_THAT(r.output, Contains("warning: c_axis: sensor auto is after_c: captures 'origin' and 'c20_still' (one robot "
                                "position, C = 0 and 20 deg) see the board turned by 2") &&
                           Contains("verdict: PASS") && Contains("captures at 5 angles"));
  // The same calibration as declared, the quarter-turned views renumbered by a turn of the board.
  const CalibrationFile a = loadCalibrationFile(dir / "auto" / "calibration.yaml");
  const CalibrationFile d = loadCalibrationFile(dir / "declared" / "calibration.yaml");
  CHECK((a.target_T_sensor.translation_mm - d.target_T_sensor.translation_mm).norm() < 1e-9);
  CHECK((a.target_T_sensor.rotation - d.target_T_sensor.rotation).norm() < 1e-12);
  REQUIRE(a.c_axis);
  REQUIRE(d.c_axis);
  CHECK((a.c_axis->direction_base - d.c_axis->direction_base).norm() < 1e-12);
  const nlohmann::json report = nlohmann::json::parse(readFile(dir / "auto" / "report.json"));
  for (const auto& cap : report["captures"]) {
    const int deg = cap["numbering_turn_deg"].get<int>();
    CHECK((deg == 0 || deg == 180));
  }
  // The pair's angle without a move of its own: told after C, the grid cannot be numbered there;
  // validate says so first, as what follows if auto finds the sensor after C.
  {
    Dataset alone = ds;
    alone.captures.erase(alone.captures.begin() + 3, alone.captures.begin() + 5);  // c20, c20_x
    REQUIRE(alone.captures[3].id == "c90");
    const auto alone_dir = dir / "alone";
    fs::create_directories(alone_dir);
    saveDataset(alone, alone_dir / "dataset.yaml");
    const auto wa = runCli("validate " + test::shellQuote(alone_dir.string()));
    CHECK_THAT(wa.output, Contains("warning: if sensor auto finds the sensor after C (a sensor on the Z carriage needs "
                                   "none of this: declare sensor: before_c if it sits there), calibrate refuses this "
                                   "dataset: at C 20 deg ('c20_still') no two captures are 10 mm") &&
                              Contains("code: c_axis_after_c"));
    const auto ra = runCliUnchecked("calibrate " + test::shellQuote(alone_dir.string()) + " --out " +
                                    test::shellQuote((alone_dir / "out").string()));
    CHECK(ra.code == 1);
    CHECK_THAT(ra.output, Contains("sensor auto is after_c") &&
                              Contains("the captures at C 20.00 deg (capture 'c20_still') have no robot move of 10 mm") &&
                              Contains("code: c_axis_after_c"));
  }
  // Without the capture repeated at one stop auto cannot tell: validate says so first.
  ds.captures.pop_back();
  saveDataset(ds, dir / "dataset.yaml");
  const auto w = runCli("validate " + test::shellQuote(dir.string()));
  CHECK_THAT(w.output, Contains("warning: calibrate refuses this dataset: sensor auto tells where the sensor sits") &&
                           Contains("code: c_axis_mounting"));
  const auto n = runCliUnchecked("calibrate " + test::shellQuote(dir.string()) + " --out " +
                                 test::shellQuote((dir / "none").string()));
  CHECK(n.code == 2);
  CHECK_THAT(n.output, Contains("no two captures are: capture the board twice at one stop") &&
                           Contains("code: c_axis_mounting"));
  CHECK_FALSE(fs::exists(dir / "none" / "calibration.yaml"));
}

namespace {

/// The row of `r` for `quantity` (a failed REQUIRE when there is none).
const RegressionRow& rowOf(const RegressionResult& r, const std::string& quantity) {
  for (const auto& row : r.rows) {
    if (row.quantity == quantity) return row;
  }
  FAIL("no row '" << quantity << "'");
  return r.rows.front();
}

}  // namespace

TEST_CASE("c axis: regress stores the axis and fails when its direction, the TCP's offset or the encoder's scale "
          "moves, and batch's JSON lines carry it",
          "[c_axis][regression][cli]") {
  const auto dir = test::scratchDir("regress_c_axis");
  SimulatorOptions o = beforeCDemoCell(33);
  simulateDataset(o, dir);
  // batch --jsonl: the axis as report.json has it.
  const auto out = test::scratchDir("regress_c_axis_batch");
  const auto batch = runCli("batch " + test::shellQuote(dir.string()) + " --out-root " + test::shellQuote(out.string()) +
                            " --jsonl " + test::shellQuote((out / "runs.jsonl").string()));
  INFO(batch.output);
  const auto line = nlohmann::json::parse(readFile(out / "runs.jsonl"));
  REQUIRE(line.contains("c_axis"));
  CHECK(line["c_axis"]["sensor"] == "before_c");
  CHECK(line["c_axis"]["status"] == "ok");
  CHECK(line["c_axis"]["encoder_scale"].get<double>() == Approx(1.005).margin(0.003));
  fs::remove_all(out);

  const fs::path file = dir / "expected.yaml";
  writeFileAtomically(file, "format: gantrycal-expected/1\nexit_code: 0\n");

  // An expectation written before the axis was stored: the axis is listed, not failed.
  const RegressionResult before = runRegression(dir, false);
  CHECK(before.ok);
  CHECK(rowOf(before, "C axis").expected == "(not stored)");
  CHECK(rowOf(before, "C axis").actual == "measured");

  // --update stores it as calibration.yaml says it (the encoder's scale near the truth's 1.005).
  REQUIRE(runRegression(dir, true).ok);
  const Expectation stored = loadExpectation(file);
  REQUIRE(stored.c_axis);
  CHECK_FALSE(stored.c_axis->tcp_on_axis);
  CHECK(stored.c_axis->sensor == "before_c");
  CHECK(stored.c_axis->encoder_scale == Approx(1.005).margin(0.003));
  CHECK((stored.c_axis->tcp_offset_mm.head<2>() - Eigen::Vector2d(30.0, 12.0)).norm() < 0.5);
  CHECK_THAT(readFile(file), Contains("c_axis:\n  sensor: before_c\n  direction: [") && Contains("c_axis_deg: 0.002"));
  const RegressionResult same = runRegression(dir, false);
  CHECK(same.ok);
  CHECK(rowOf(same, "C axis").actual == "measured");
  CHECK(rowOf(same, "C axis vs expected (deg)").ok);

  // Each quantity moved just past its tolerance fails alone, and only its row.
  auto failsOnly = [&](const std::string& quantity, const std::function<void(Expectation&)>& move) {
    Expectation e = stored;
    move(e);
    saveExpectation(e, file);
    const RegressionResult r = runRegression(dir, false);
    CHECK_FALSE(r.ok);
    for (const auto& row : r.rows) {
      INFO(row.quantity << ": " << row.actual << " (" << row.limit << ")");
      CHECK(row.ok == (row.quantity != quantity));
    }
  };
  failsOnly("C axis vs expected (deg)", [](Expectation& e) {
    e.c_axis->direction = Eigen::AngleAxisd(0.003 / calib::kDegPerRad, Eigen::Vector3d::UnitX()) * e.c_axis->direction;
  });
  failsOnly("TCP offset vs expected (mm)", [](Expectation& e) { e.c_axis->tcp_offset_mm.y() += 0.012; });
  failsOnly("encoder scale vs expected", [](Expectation& e) { e.c_axis->encoder_scale -= 1.2e-5; });
  // The direction turned round alone is the turn the other way (read as -u with -scale, z up).
  failsOnly("encoder scale vs expected", [](Expectation& e) { e.c_axis->direction = -e.c_axis->direction; });
  failsOnly("C axis sensor", [](Expectation& e) { e.c_axis->sensor = "after_c"; });
  {  // ... and with the scale's sign too it is the same turn: nothing moved.
    Expectation e = stored;
    e.c_axis->direction = -e.c_axis->direction;
    e.c_axis->encoder_scale = -e.c_axis->encoder_scale;
    saveExpectation(e, file);
    CHECK(runRegression(dir, false).ok);
  }
  // Stored as the TCP on the axis while this run measured an offset: the state row fails.
  failsOnly("C axis", [](Expectation& e) {
    ExpectedCAxis on_axis;
    on_axis.tcp_on_axis = true;
    e.c_axis = on_axis;
  });
  // The tolerances are kept by --update.
  {
    Expectation e = stored;
    e.tolerance_encoder_scale = 2e-5;
    e.truth_encoder_scale = 0.003;
    saveExpectation(e, file);
    REQUIRE(runRegression(dir, true).ok);
    const Expectation kept = loadExpectation(file);
    CHECK(kept.tolerance_encoder_scale == 2e-5);
    CHECK(kept.truth_encoder_scale == 0.003);
  }

  // Against truth.yaml: within bounds of a few sigma it passes; a bound tighter than the error fails.
  Expectation e = stored;
  e.truth_c_axis_deg = 0.5;
  e.truth_tcp_offset_mm = 0.5;
  e.truth_encoder_scale = 0.003;
  saveExpectation(e, file);
  const RegressionResult truthful = runRegression(dir, false);
  CHECK(truthful.ok);
  const double tilt_error_deg = std::stod(rowOf(truthful, "C axis vs truth (deg)").actual);
  CHECK(tilt_error_deg > 0.0);
  CHECK(rowOf(truthful, "encoder scale vs truth").expected == "1.0050000");
  e.truth_c_axis_deg = tilt_error_deg / 2;
  saveExpectation(e, file);
  CHECK_FALSE(rowOf(runRegression(dir, false), "C axis vs truth (deg)").ok);

  // The TCP on the axis (no offset): stored as such, and compared as such.
  const auto on_axis = test::scratchDir("regress_c_axis_on_axis");
  o.c_offset_mm = Eigen::Vector3d::Zero();
  simulateDataset(o, on_axis);
  writeFileAtomically(on_axis / "expected.yaml", "format: gantrycal-expected/1\nexit_code: 0\n");
  REQUIRE(runRegression(on_axis, true).ok);
  CHECK_THAT(readFile(on_axis / "expected.yaml"), Contains("c_axis:\n  sensor: before_c\n  tcp_on_axis: true\n"));
  const RegressionResult on = runRegression(on_axis, false);
  CHECK(on.ok);
  CHECK(rowOf(on, "C axis").actual == "TCP on the axis");
  Expectation measured = loadExpectation(on_axis / "expected.yaml");
  measured.c_axis = stored.c_axis;  // stored as measured: the run's TCP on the axis fails the state row
  saveExpectation(measured, on_axis / "expected.yaml");
  const RegressionResult moved_off = runRegression(on_axis, false);
  CHECK_FALSE(moved_off.ok);
  CHECK_FALSE(rowOf(moved_off, "C axis").ok);

  // Bounds on an axis where the dataset has none: said, not skipped.
  const auto plain = test::scratchDir("regress_c_axis_none");
  o.c_axis = false;
  o.c_offset_mm = Eigen::Vector3d(30.0, 12.0, 0.0);
  simulateDataset(o, plain);
  writeFileAtomically(plain / "expected.yaml",
                      "format: gantrycal-expected/1\nexit_code: 0\ntruth:\n  c_axis_deg: 0.1\n");
  const RegressionResult none = runRegression(plain, false);
  CHECK_FALSE(none.ok);
  CHECK(rowOf(none, "C axis vs truth").actual == "truth.yaml: none, run: none");
}
