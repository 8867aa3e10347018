// The whole pipeline on simulated datasets: it recovers the simulator's truth, and each way the
// data can make calibration impossible ends in the right exit code with a message naming it.
#include "test_support.h"

#include <gantrycal/pipeline/regression.h>
#include <gantrycal/pipeline/runner.h>
#include <gantrycal/pipeline/simulator.h>

#include <pcl/io/pcd_io.h>

namespace fs = std::filesystem;
using namespace gantrycal;
using namespace gantrycal::pipeline;
using Catch::Matchers::Contains;

namespace {

SimulatorOptions smallCell(std::uint64_t seed) {
  SimulatorOptions o = simulatorPreset("demo");
  o.seed = seed;
  o.clutter_count = 1;
  return o;
}

CalibrationRun simulateAndRun(const std::string& name, const SimulatorOptions& o, const PipelineConfig& config = {},
                              Truth* truth = nullptr) {
  const auto dir = test::scratchDir(name);
  const SimulationResult sim = simulateDataset(o, dir);
  if (truth) *truth = sim.truth;
  RunOptions options;
  options.thumbnails = false;
  return runCalibration(loadDataset(dir), config, options);
}

}  // namespace

TEST_CASE("calibrate recovers the simulator's tool_T_sensor on a paper-like cell", "[runner][sim]") {
  Truth truth;
  const CalibrationRun run = simulateAndRun("runner_demo", smallCell(11), {}, &truth);
  INFO(run.error);
  REQUIRE(run.ok);
  CHECK(run.exit_code == kExitOk);
  REQUIRE(run.captures.size() == 3);
  for (const auto& c : run.captures) {
    CHECK(c.markers_found == 63);
    CHECK(c.markers_valid == 63);
    CHECK(c.stages.size() == 4);
  }
  const auto& s = *run.solve;
  CHECK(rotationAngleDeg(s.tool_R_sensor, truth.tool_R_sensor) < 0.05);
  // t is the sensor's origin, ~400 mm from the board: the rotation's uncertainty times that
  // lever arm dominates it. It must lie within 4 of its own reported sigmas of the truth.
  REQUIRE(s.uncertainty);
  const Eigen::Vector3d t_error = s.tool_t_sensor_mm - truth.tool_t_sensor_mm;
  INFO("t error " << t_error.transpose() << ", sigma " << s.uncertainty->translation_mm.transpose());
  for (int axis = 0; axis < 3; ++axis) CHECK(std::abs(t_error(axis)) < 4.0 * s.uncertainty->translation_mm(axis));
  CHECK(t_error.norm() < 0.5);
  CHECK(s.checks.size() == 16);
  CHECK(s.check_mean_mm < 0.15);
  CHECK(run.timings_s.count("solve") == 1);
  CHECK(run.timings_s.at("total") > 0);
}

TEST_CASE("the published interpolation and rotation are selectable and give a result too", "[runner][sim]") {
  PipelineConfig config;
  config.set("interpolate.method=area_ratio");
  config.set("solve.method=paper");
  Truth truth;
  const CalibrationRun run = simulateAndRun("runner_paper", smallCell(12), config, &truth);
  INFO(run.error);
  REQUIRE(run.ok);
  CHECK(run.solve->method == calib::Method::paper);
  CHECK((run.solve->tool_t_sensor_mm - truth.tool_t_sensor_mm).norm() < 1.0);
}

TEST_CASE("collinear moves cannot give the rotation: exit 1, saying which move to add", "[runner][sim][errors]") {
  SimulatorOptions o = smallCell(13);
  o.moves_mm = {{60, 0, 0}, {30, 0, 0}};
  const CalibrationRun run = simulateAndRun("runner_collinear", o);
  CHECK_FALSE(run.ok);
  CHECK(run.exit_code == kExitNotPossible);
  CHECK_THAT(run.error, Contains("move"));
}

TEST_CASE("clouds declared in metres that are in millimetres: exit 1, naming the units", "[runner][sim][errors]") {
  PipelineConfig config;
  config.set("load.cloud_units=m");
  const CalibrationRun run = simulateAndRun("runner_units", smallCell(14), config);
  CHECK_FALSE(run.ok);
  CHECK(run.exit_code == kExitNotPossible);
  CHECK_THAT(run.error, Contains("units") || Contains("metres") || Contains("mm"));
}

TEST_CASE("contacts that disagree with no consensus: exit 1, unless a best effort is asked for",
          "[runner][sim][errors]") {
  SimulatorOptions o = smallCell(15);
  o.contact_offsets = {{{}, 1, {0.5, 0.5, 0}}, {{}, 3, {0, -1, 0}}, {{}, 4, {1, 0, 0}}};
  const auto dir = test::scratchDir("runner_consensus");
  simulateDataset(o, dir);
  const Dataset ds = loadDataset(dir);
  RunOptions options;
  options.thumbnails = false;
  const CalibrationRun strict = runCalibration(ds, {}, options);
  CHECK_FALSE(strict.ok);
  CHECK(strict.exit_code == kExitNotPossible);
  CHECK_THAT(strict.error, Contains("contact"));

  PipelineConfig lenient;
  lenient.set("solve.accept_best_effort=true");
  const CalibrationRun best = runCalibration(ds, lenient, options);
  REQUIRE(best.ok);
  CHECK(best.solve->best_effort);
  CHECK_FALSE(best.warnings.empty());
}

TEST_CASE("a capture without the board: exit 1 naming the capture", "[runner][sim][errors]") {
  const auto dir = test::scratchDir("runner_noboard");
  simulateDataset(smallCell(16), dir);
  Dataset ds = loadDataset(dir);
  // Replace capture 'x' by a flat table: a plane, no pattern.
  pcl::PointCloud<pcl::PointXYZI> table(640, 512);
  for (int v = 0; v < 512; ++v)
    for (int u = 0; u < 640; ++u) table.at(u, v) = {0.5f * (u - 320), 0.5f * (v - 256), 400.0f, 120.0f};
  pcl::io::savePCDFileBinary(ds.captures[1].cloud.string(), table);
  ds.captures[1].image.reset();
  const CalibrationRun run = runCalibration(ds, {}, {});
  CHECK_FALSE(run.ok);
  CHECK(run.exit_code == kExitNotPossible);
  CHECK_THAT(run.error, Contains("capture '" + ds.captures[1].id + "'"));
}

TEST_CASE("an unreadable capture: exit 2 naming the file", "[runner][errors]") {
  const auto dir = test::scratchDir("runner_unreadable");
  simulateDataset(smallCell(17), dir);
  Dataset ds = loadDataset(dir);
  fs::remove(ds.captures[2].cloud);
  const CalibrationRun run = runCalibration(ds, {}, {});
  CHECK(run.exit_code == kExitBadInput);
  CHECK_THAT(run.error, Contains(ds.captures[2].cloud.filename().string()) && Contains("not found"));
}

TEST_CASE("solver indices are named as the dataset names them", "[runner]") {
  Dataset ds;
  ds.board.rows = 7;
  ds.board.cols = 9;
  ds.captures.resize(3);
  ds.captures[0].id = "origin";
  ds.captures[2].id = "y";
  CHECK(nameIndices("capture 2 and marker 54 disagree; add a move from capture 0", ds) ==
        "capture 'y' and marker [6, 0] disagree; add a move from capture 'origin'");
  CHECK(nameIndices("63 markers in 3 captures", ds) == "63 markers in 3 captures");
  ds.contacts.resize(4);
  CHECK(nameIndices("contact 3 (marker 62) disagrees", ds) == "contacts[3] (marker [6, 8]) disagrees");
}
