// The whole pipeline on simulated datasets: it recovers the simulator's truth, and each way the
// data can make calibration impossible ends in the right exit code with a message naming it.
#include "test_support.h"

#include <gantrycal/pipeline/export.h>
#include <gantrycal/pipeline/regression.h>
#include <gantrycal/pipeline/report.h>
#include <gantrycal/pipeline/runner.h>
#include <gantrycal/pipeline/simulator.h>

#include <fmt/format.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include <cstring>
#include <functional>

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

/// Small and quick: 400 x 320 images, no clutter.
SimulatorOptions tinyCell(std::uint64_t seed) {
  SimulatorOptions o = smallCell(seed);
  o.width_px = 400;
  o.height_px = 320;
  o.clutter_count = 0;
  return o;
}

/// Re-writes a capture's organized cloud (and so its image, held in the cloud's rgb) flipped in
/// its grid, as a camera's ReverseX / ReverseY setting does: the point at column u, row v moves
/// to column W-1-u (flip_columns) and/or row H-1-v (flip_rows); the point values stay.
void flipCapture(const fs::path& pcd, bool flip_columns, bool flip_rows) {
  pcl::PCLPointCloud2 in;
  REQUIRE(pcl::io::loadPCDFile(pcd.string(), in) == 0);
  pcl::PCLPointCloud2 out = in;
  const std::size_t w = in.width, h = in.height, step = in.point_step;
  for (std::size_t v = 0; v < h; ++v)
    for (std::size_t u = 0; u < w; ++u) {
      const std::size_t su = flip_columns ? w - 1 - u : u, sv = flip_rows ? h - 1 - v : v;
      std::memcpy(&out.data[(v * w + u) * step], &in.data[(sv * w + su) * step], step);
    }
  REQUIRE(pcl::io::savePCDFile(pcd.string(), out, Eigen::Vector4f::Zero(), Eigen::Quaternionf::Identity(), true) == 0);
}

/// A capture with markers at sensor_R_board * board position + origin, labelled by `label`
/// (physical [r, c] -> the [row, col] it is given), for checkBoardOrientation on its own.
CaptureResult syntheticCapture(const std::string& id, const Board& board, const Eigen::Vector3d& origin,
                               const std::function<std::pair<int, int>(int, int)>& label) {
  CaptureResult c;
  c.id = id;
  c.ok = true;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                            Eigen::AngleAxisd(3.1, Eigen::Vector3d::UnitX()).toRotationMatrix();
  for (int pr = 0; pr < board.rows; ++pr)
    for (int pc = 0; pc < board.cols; ++pc) {
      const auto [lr, lc] = label(pr, pc);
      filters::PointMarker m;
      const int id_physical = pr * board.cols + pc;
      const Eigen::Vector2d b = board.position(id_physical);
      const Eigen::Vector3d p = r * Eigen::Vector3d(b.x(), b.y(), 0.0) + origin;
      m.x = static_cast<float>(p.x());
      m.y = static_cast<float>(p.y());
      m.z = static_cast<float>(p.z());
      if (board.isGrid()) {
        m.row = lr;
        m.col = lc;
        m.id = lr * board.cols + lc;
      } else {
        m.id = id_physical;  // ChArUco: ids are printed, whatever the image's orientation
      }
      m.weight = 1.0f;
      m.status = static_cast<std::int32_t>(filters::MarkerStatus::ok);
      c.markers.push_back(m);
    }
  return c;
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
    CHECK(c.stages.size() == 5);  // load, segment, extract, plane, interpolate
    CHECK(c.found_in_region == 1);  // the board is the first planar segment here: one search
    CHECK(c.plane_segment == 0);
    CHECK(c.markers_off_plane == 0);
  }
  const auto& s = *run.eye_in_hand;
  CHECK(rotationAngleDeg(s.rotation, truth.tool_R_sensor) < 0.05);
  // t is the sensor's origin, ~400 mm from the board: the rotation's uncertainty times that
  // lever arm dominates it. It must lie within 4 of its own reported sigmas of the truth.
  REQUIRE(s.uncertainty);
  const Eigen::Vector3d t_error = s.translation_mm - truth.tool_t_sensor_mm;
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
  CHECK(run.eye_in_hand->method == calib::Method::paper);
  CHECK((run.eye_in_hand->translation_mm - truth.tool_t_sensor_mm).norm() < 1.0);
}

TEST_CASE("collinear moves cannot give the rotation: exit 1, saying which move to add", "[runner][sim][errors]") {
  SimulatorOptions o = smallCell(13);
  o.moves_mm = {{60, 0, 0}, {30, 0, 0}};
  const CalibrationRun run = simulateAndRun("runner_collinear", o);
  CHECK_FALSE(run.ok);
  CHECK(run.exit_code == kExitNotPossible);
  CHECK_THAT(run.error, Contains("move"));
}

TEST_CASE("clouds declared in metres that are in millimetres: bad input (2), naming the units and the fix",
          "[runner][sim][errors]") {
  // Issue 12: a declared unit the data contradict is bad input (it was exit 1 from a later stage).
  PipelineConfig config;
  config.set("load.cloud_units=m");
  const CalibrationRun run = simulateAndRun("runner_units", smallCell(14), config);
  CHECK_FALSE(run.ok);
  CHECK(run.exit_code == kExitBadInput);
  CHECK_THAT(run.error, Contains("capture '") && Contains("looks like millimetres") && Contains("cloud_units: mm"));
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
  CHECK(best.eye_in_hand->best_effort);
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
  const calib::Naming naming = datasetNaming(ds);
  CHECK(naming.ofCapture(2) + " and " + naming.ofMarker(54) + " disagree; add a move from " + naming.ofCapture(0) ==
        "capture 'y' and marker [6, 0] disagree; add a move from capture 'origin'");
  CHECK(naming.ofCapture(3) == "capture 3");  // not in the dataset: calib's spelling
  ds.contacts.resize(4);
  ds.checks.resize(1);
  const calib::Naming more = datasetNaming(ds);
  CHECK(more.ofContact(3) + " (" + more.ofMarker(62) + ") disagrees" == "contacts[3] (marker [6, 8]) disagrees");
  CHECK(more.ofCheck(0) == "checks[0]");
  CHECK(more.ofContact(4) == "contact 4");
}

TEST_CASE("a capture turned 180 deg in its grid (camera flip settings): exit 1 naming it, mirrored: exit 2",
          "[runner][sim][errors][orientation]") {
  const auto dir = test::scratchDir("runner_flipped");
  simulateDataset(tinyCell(21), dir);
  const Dataset ds = loadDataset(dir);
  RunOptions options;
  options.thumbnails = false;
  const CalibrationRun plain = runCalibration(ds, {}, options);
  INFO(plain.error);
  REQUIRE(plain.ok);  // the unflipped dataset still calibrates
  CHECK(plain.warnings.empty());

  const fs::path x = ds.captures[1].cloud;
  const fs::path original = dir / "x_original.pcd";
  fs::copy_file(x, original);
  // Turned 180 deg: the grid stays right-handed against its points (a warning when loaded), and
  // the capture is refused against the first.
  fs::copy_file(original, x, fs::copy_options::overwrite_existing);
  flipCapture(x, true, true);
  const CalibrationRun turned = runCalibration(ds, {}, options);
  CHECK_FALSE(turned.ok);
  CHECK(turned.exit_code == kExitNotPossible);
  CHECK_FALSE(turned.eye_in_hand);  // refused before the solve
  CHECK_THAT(turned.error, Contains("rotated or mirrored") && Contains("capture 'x'") && Contains("capture 'origin'") &&
                               Contains("turned 180 deg") && Contains("ReverseX") && Contains("keep the board fixed") &&
                               Contains("capture again"));
  // Mirrored: the grid is left-handed against its points, refused when loaded (issue 25), naming
  // the flip setting among the causes.
  struct Case { bool columns, rows; const char* axis; const char* setting; };
  for (const Case& c : {Case{true, false, "x decreases along the image's columns", "ReverseX"},
                        Case{false, true, "y decreases along the image's rows", "ReverseY"}}) {
    CAPTURE(c.axis);
    fs::copy_file(original, x, fs::copy_options::overwrite_existing);
    flipCapture(x, c.columns, c.rows);
    const CalibrationRun run = runCalibration(ds, {}, options);
    CHECK_FALSE(run.ok);
    CHECK(run.exit_code == kExitBadInput);
    CHECK_FALSE(run.eye_in_hand);
    CHECK_THAT(run.error, Contains("capture 'x'") && Contains("left-handed against its grid") && Contains(c.axis) &&
                              Contains(c.setting) && Contains("turn it off and capture again"));
  }
}

TEST_CASE("a chessboard turned 180 deg on the table shows it by its corner square (rows + cols odd): exit 1",
          "[runner][sim][errors][orientation]") {
  // 7 x 8 inner corners: the squares at the board's two ends differ. Turned 180 deg about its
  // centre, the board's markers lie where they were (its axes agree), but every square shows the
  // other shade: the same pose printed light on dark is exactly what the turned board looks like
  // inside the pattern.
  SimulatorOptions o = tinyCell(22);
  o.board.cols = 8;
  const auto dir = test::scratchDir("runner_turned_on_table");
  simulateDataset(o, dir);
  o.print = calib::Polarity::light_on_dark;
  const auto turned_dir = test::scratchDir("runner_turned_on_table_inverse");
  simulateDataset(o, turned_dir);
  const Dataset ds = loadDataset(dir);
  fs::copy_file(loadDataset(turned_dir).captures[1].cloud, ds.captures[1].cloud, fs::copy_options::overwrite_existing);
  RunOptions options;
  options.thumbnails = false;
  const CalibrationRun run = runCalibration(ds, {}, options);
  CHECK(run.exit_code == kExitNotPossible);
  CHECK_THAT(run.error, Contains("rotated or mirrored") && Contains("capture 'x'") && Contains("turned 180 deg") &&
                            Contains("square diagonally outside marker [0, 0] is light here and dark in capture 'origin'"));
  REQUIRE(run.captures.size() == 3);
  CHECK(run.captures[0].corner_square == filters::SquareShade::dark);
  CHECK(run.captures[2].corner_square == filters::SquareShade::dark);
}

TEST_CASE("checkBoardOrientation: ChArUco ids, missing markers and captures too sparse to check",
          "[runner][orientation]") {
  Dataset ds;
  ds.board = Board::charuco(6, 5, 20.0, 15.0, "DICT_5X5_100");
  const Board board = ds.board;
  auto same = [](int r, int c) { return std::pair(r, c); };
  std::vector<CaptureResult> captures = {syntheticCapture("origin", board, {-50, -40, 400}, same),
                                         syntheticCapture("x", board, {10, -40, 400}, same),
                                         syntheticCapture("y", board, {-50, 20, 400}, same)};
  // Markers hidden in one capture, and a capture with only one row of corners: still agree, the
  // sparse one is named as not checked.
  captures[1].markers.erase(captures[1].markers.begin(), captures[1].markers.begin() + 7);
  captures[2].markers.resize(static_cast<std::size_t>(board.cols));
  std::vector<std::string> warnings;
  CHECK_FALSE(checkBoardOrientation(ds, captures, &warnings));
  REQUIRE(warnings.size() == 1);
  CHECK_THAT(warnings[0], Contains("capture 'y'") && Contains("not checked") && Contains("one line"));

  // A ChArUco board turned 180 deg on the table keeps its ids: its axes reverse.
  captures[2] = syntheticCapture("y", board, {-50, 20, 400}, same);
  for (auto& m : captures[2].markers) {
    m.x = -m.x;
    m.y = -m.y;
  }
  const auto turned = checkBoardOrientation(ds, captures);
  REQUIRE(turned);
  CHECK_THAT(*turned, Contains("capture 'y'") && Contains("turned 180 deg") && Contains("rotated or mirrored") &&
                          Contains("ChArUco corners keep their ids"));

  // A square chessboard grid numbered from an image turned a quarter.
  Dataset grid;
  grid.board.rows = grid.board.cols = 5;
  grid.board.spacing_mm = 15.0;
  const Board square = grid.board;
  const std::vector<CaptureResult> quarter = {
      syntheticCapture("origin", square, {-30, -30, 400}, same),
      syntheticCapture("x", square, {30, -30, 400}, [](int r, int c) { return std::pair(c, 4 - r); })};
  const auto q = checkBoardOrientation(grid, quarter);
  REQUIRE(q);
  CHECK_THAT(*q, Contains("turned by 90 deg") && Contains("capture 'x'"));
}

TEST_CASE("runCalibration: one capture's data copied under two ids is bad input (2), not a smaller sigma",
          "[runner][sim][errors]") {
  const auto dir = test::scratchDir("runner_copied_capture");
  SimulatorOptions o = tinyCell(23);
  o.moves_mm = {{40.0, 0.0, 0.0}, {0.0, 40.0, 0.0}, {30.0, 30.0, 0.0}};
  simulateDataset(o, dir);
  const Dataset ds = loadDataset(dir);
  fs::copy_file(ds.captures[1].cloud, ds.captures[3].cloud, fs::copy_options::overwrite_existing);
  if (ds.captures[1].image) fs::copy_file(*ds.captures[1].image, *ds.captures[3].image, fs::copy_options::overwrite_existing);
  RunOptions options;
  options.thumbnails = false;
  const CalibrationRun run = runCalibration(ds, PipelineConfig(), options);
  CHECK_FALSE(run.ok);
  CHECK(run.exit_code == kExitBadInput);
  CHECK_THAT(run.error, Contains("captures '" + ds.captures[1].id + "' and '" + ds.captures[3].id + "'") &&
                            Contains("hold the same data"));
}

TEST_CASE("one contact and no checks: a warning that the translation cannot be verified", "[runner][sim]") {
  SimulatorOptions o = tinyCell(62);
  o.contact_count = 1;
  o.check_count = 0;
  const CalibrationRun run = simulateAndRun("runner_one_contact", o);
  INFO(run.error);
  REQUIRE(run.ok);
  std::string all;
  for (const auto& w : run.warnings) all += w + "\n";
  CHECK_THAT(all, Contains("cannot be verified") && Contains("touch 2 or more markers") && Contains("add checks"));

  o.check_count = 4;  // with checks the translation can be verified: no such warning
  const CalibrationRun checked = simulateAndRun("runner_one_contact_checks", o);
  REQUIRE(checked.ok);
  for (const auto& w : checked.warnings) CHECK_THAT(w, !Contains("cannot be verified"));
}

TEST_CASE("board.spacing against the markers' measured pitch: a gross mismatch is bad input, a small one a warning",
          "[runner][sim][errors]") {
  const auto dir = test::scratchDir("runner_spacing");
  const SimulatorOptions o = tinyCell(24);
  simulateDataset(o, dir);
  Dataset ds = loadDataset(dir);
  const double real_mm = ds.board.spacing_mm;
  RunOptions options;
  options.thumbnails = false;

  ds.board.spacing_mm = 2.0 * real_mm;  // the spacing of a board twice as large
  const CalibrationRun doubled = runCalibration(ds, PipelineConfig(), options);
  CHECK_FALSE(doubled.ok);
  CHECK(doubled.exit_code == kExitBadInput);
  // The measured pitch is the simulated cell's own (within 1 % of the true spacing at 400 x 320).
  CHECK_THAT(doubled.error, Contains("board.spacing is " + fmt::format("{:g}", 2.0 * real_mm) + " mm") &&
                                Contains("mm apart in the clouds") && Contains("set board.spacing: "));
  const auto at = doubled.error.find("set board.spacing: ");
  REQUIRE(at != std::string::npos);
  CHECK(std::stod(doubled.error.substr(at + 19)) == Approx(real_mm).epsilon(0.01));

  ds.board.spacing_mm = 1.02 * real_mm;  // "fit to page": a 2 % smaller print than declared
  const CalibrationRun scaled = runCalibration(ds, PipelineConfig(), options);
  INFO(scaled.error);
  CHECK(scaled.ok);
  std::string all;
  for (const auto& w : scaled.warnings) all += w + "\n";
  // The robot is the ruler: the sensor measured to agree with it, so the pitch left is the print's.
  CHECK_THAT(all, Contains("the board is printed at 98.0 %") && Contains(fmt::format("not {:g}", 1.02 * real_mm)));
  REQUIRE(scaled.board_pitch);
  CHECK(scaled.board_pitch_corrected);
  CHECK(std::abs(scaled.board_pitch->ratio - 1.0 / 1.02) < 3.0 * scaled.board_pitch->sigma + 2e-4);

  ds.board.spacing_mm = real_mm;
  const CalibrationRun exact = runCalibration(ds, PipelineConfig(), options);
  REQUIRE(exact.ok);
  for (const auto& w : exact.warnings) CHECK_THAT(w, !Contains("printed at"));
  REQUIRE(exact.board_pitch);
  CHECK(std::abs(exact.board_pitch->ratio - 1.0) < 3.0 * exact.board_pitch->sigma + 2e-4);
}

TEST_CASE("the robot as the ruler: a sensor 0.5 % short is measured, corrected and stated", "[runner][sim][scale]") {
  SimulatorOptions o = tinyCell(71);
  o.render.depth_scale = 0.995;
  o.moves_mm = {{60, 0, 0}, {0, 60, 0}, {0, 0, -40}};
  Truth truth;
  const CalibrationRun run = simulateAndRun("runner_sensor_scale", o, {}, &truth);
  INFO(run.error);
  REQUIRE(run.ok);
  const auto& s = *run.eye_in_hand;
  REQUIRE(s.sensor_scale);
  CHECK(s.sensor_correction.applied);
  CHECK(std::abs(s.sensor_scale->sensor_vs_robot - 0.995) < 3.0 * s.sensor_scale->sigma);
  CHECK((s.translation_mm - truth.tool_t_sensor_mm).norm() < 0.4);
  CHECK(s.sensor_correction.uncorrected_translation_shift_mm > 1.0);
  std::string all;
  for (const auto& w : run.warnings) all += w + "\n";
  CHECK_THAT(all, Contains("the sensor measures 0.") && Contains("% short") && Contains("corrected"));
  for (const auto& w : run.warnings) CHECK_THAT(w, !Contains("printed at"));  // the board is as declared
  // calibration.yaml carries the correction, report.json the three rulers.
  const std::string yaml = calibrationYaml(run);
  CHECK_THAT(yaml, Contains("sensor_correction:") && Contains("scale: ") && Contains("sigma: "));
  const auto scales = reportJson(run)["diagnostics"]["scales"];
  CHECK(scales["sensor_vs_robot"].get<double>() == Approx(s.sensor_scale->sensor_vs_robot));
  CHECK(scales["sensor_corrected"].get<bool>());
  CHECK(std::abs(scales["board_vs_declared"].get<double>() - 1.0) < 3.0 * scales["board_vs_declared_sigma"].get<double>() + 2e-4);

  // The rigid model on request: exit 1 naming the scale, never "moves too short".
  PipelineConfig fixed;
  fixed.solve.sensor_scale.mode = gantrycal::calib::SensorScaleMode::fixed;
  RunOptions options;
  options.thumbnails = false;
  const CalibrationRun rigid =
      runCalibration(loadDataset(fs::path(GANTRYCAL_BINARY_DIR) / "test_scratch" / "runner_sensor_scale"), fixed, options);
  CHECK(rigid.exit_code == kExitNotPossible);
  CHECK_THAT(rigid.error, Contains("the sensor measures 0.") && Contains("solve.sensor_scale=fixed") &&
                              !Contains("too short"));
  // The pitch in the clouds (the sensor's 0.5 % short) is named, with why its cause stays open:
  // not "without robot moves" -- there are moves; the sensor's scale was refused.
  std::string rigid_warnings;
  for (const auto& w : rigid.warnings) rigid_warnings += w + "\n";
  CHECK_THAT(rigid_warnings, Contains("the sensor's own scale is off against the robot's moves") &&
                      !Contains("without robot moves"));
}

TEST_CASE("a board printed at 97 to 103 %: named with its real pitch, the calibration unchanged", "[runner][sim][scale]") {
  // The same cell printed true: what "unchanged" is measured against.
  Truth truth;
  const CalibrationRun exact = simulateAndRun("runner_print_exact", tinyCell(72), {}, &truth);
  REQUIRE(exact.ok);
  const auto [print, words] = GENERATE(table<double, const char*>(
      {{0.97, "the board is printed at 97.0 %"}, {0.985, "the board is printed at 98.5 %"}, {1.03, "the board is printed at 103.0 %"}}));
  CAPTURE(print);
  SimulatorOptions o = tinyCell(72);
  o.print_scale = print;
  const CalibrationRun run = simulateAndRun("runner_print_scale", o);
  INFO(run.error);
  REQUIRE(run.ok);
  REQUIRE(run.board_pitch);
  CHECK(std::abs(run.board_pitch->ratio - print) < 3.0 * run.board_pitch->sigma + 2e-4);
  std::string all;
  for (const auto& w : run.warnings) all += w + "\n";
  INFO(all);
  CHECK_THAT(all, Contains(words) && Contains("not 15"));
  CHECK_FALSE(run.eye_in_hand->sensor_correction.applied);
  CHECK((run.eye_in_hand->translation_mm - truth.tool_t_sensor_mm).norm() < 0.4);
  // Unchanged: the board's print does not enter the solve (the same noise draws as the exact print).
  CHECK((run.eye_in_hand->translation_mm - exact.eye_in_hand->translation_mm).norm() < 0.1);
  CHECK(rotationAngleDeg(run.eye_in_hand->rotation, exact.eye_in_hand->rotation) < 0.02);
}

// ---- mounting: eye_to_hand (issue 15) ------------------------------------------------------------

namespace {

/// A fixed sensor over a tiny cell: `views` captures of the static board, 5 touched markers.
SimulatorOptions fixedSensorCell(std::uint64_t seed, int views = 3) {
  SimulatorOptions o = tinyCell(seed);
  o.eye_to_hand = true;
  o.views = views;
  o.contact_count = 5;
  return o;
}

}  // namespace

TEST_CASE("eye_to_hand: calibrate recovers the simulator's base_T_sensor and writes it as such",
          "[runner][sim][eye_to_hand]") {
  Truth truth;
  const auto dir = test::scratchDir("runner_eye_to_hand");
  const SimulationResult sim = simulateDataset(fixedSensorCell(31), dir);
  truth = loadTruth(dir);  // base_T_sensor read back from truth.yaml
  CHECK(truth.options.eye_to_hand);
  CHECK((truth.tool_t_sensor_mm - sim.truth.tool_t_sensor_mm).norm() < 1e-9);
  const Dataset ds = loadDataset(dir);
  REQUIRE(ds.mounting == Mounting::eye_to_hand);
  RunOptions options;
  options.thumbnails = false;
  const CalibrationRun run = runCalibration(ds, {}, options);
  INFO(run.error);
  REQUIRE(run.ok);
  REQUIRE(run.eye_to_hand);
  const auto& s = *run.calibration();
  REQUIRE(s.uncertainty);
  const Eigen::Vector3d t_error = s.translation_mm - truth.tool_t_sensor_mm;
  INFO("t error " << t_error.transpose() << ", sigma " << s.uncertainty->translation_mm.transpose());
  CHECK(rotationAngleDeg(s.rotation, truth.tool_R_sensor) < 4.0 * s.uncertainty->rotation_deg);
  for (int axis = 0; axis < 3; ++axis) CHECK(std::abs(t_error(axis)) < 4.0 * s.uncertainty->translation_mm(axis));
  CHECK(run.eye_to_hand->board.fitted);
  CHECK(run.eye_to_hand->outlier_contacts.empty());
  CHECK(s.checks.size() == 16);
  REQUIRE(s.check_gate);
  CHECK(s.check_gate->pass());
  // calibration.yaml says which transform it holds (docs/outputs.md).
  const std::string yaml = calibrationYaml(run);
  CHECK_THAT(yaml, Contains("mounting: eye_to_hand"));
  CHECK_THAT(yaml, Contains("transform: base_T_sensor"));
  CHECK_THAT(yaml, Contains("p_base = rotation * p_sensor + translation"));
  const auto report = reportJson(run);
  CHECK(report["calibration"]["transform"] == "base_T_sensor");
  CHECK(report["solve"]["status"] == "ok");
  CHECK(report["diagnostics"]["eye_to_hand"]["board_model"]["fitted"] == true);
  CHECK(report["diagnostics"]["eye_to_hand"]["captures"].size() == 3);
  // The simulated sensor's scale is exact: the touches measure 1 within 4 sigma.
  const double scale = report["diagnostics"]["scales"]["sensor_vs_robot"].get<double>();
  CHECK(std::abs(scale - 1.0) < 4.0 * report["diagnostics"]["scales"]["sensor_vs_robot_sigma"].get<double>());
  // report.html: the fixed sensor's section instead of the robot's stops, no robot positions.
  const std::string html = reportHtml(run);
  CHECK_THAT(html, Contains("<h2>Fixed sensor</h2>") && Contains("base_T_sensor (p_base = R p_sensor + t, mm)"));
  CHECK_THAT(html, !Contains("Robot moves") && !Contains(", robot ["));
  // export and locate read it as base_T_sensor: frames base / sensor, points without a robot.
  const CalibrationFile file = parseCalibrationYaml(yaml, dir / "result" / "calibration.yaml");
  CHECK(file.eye_to_hand);
  ExportOptions tf2;
  tf2.format = ExportFormat::tf2;
  CHECK_THAT(exportCalibration(file, tf2).text, Contains("--frame-id base --child-frame-id sensor"));
  for (const auto& c : s.checks) {
    const auto m = std::find_if(run.eye_to_hand->markers.begin(), run.eye_to_hand->markers.end(),
                                [&](const calib::EyeToHandMarker& e) { return e.marker == c.marker; });
    REQUIRE(m != run.eye_to_hand->markers.end());
    const LocatedPoint located = locatePoint(file, m->mean_mm);
    INFO("check on marker " << c.marker << ": located " << located.base_mm.transpose() << ", touched "
                            << c.measured_mm.transpose());
    CHECK((located.base_mm - c.measured_mm).norm() < 4.0 * c.expected_error_mm + 0.05);
    REQUIRE(located.sigma_mm);
  }
}

TEST_CASE("eye_to_hand: one capture is enough, and a bad touch among 5 is named and left out",
          "[runner][sim][eye_to_hand]") {
  SimulatorOptions o = fixedSensorCell(32, 1);
  o.contact_offsets.push_back({{}, 2, Eigen::Vector3d(0.0, 1.0, 0.0)});  // the 2nd contact 1 mm off in Y
  Truth truth;
  const CalibrationRun run = simulateAndRun("runner_eye_to_hand_bad_touch", o, {}, &truth);
  INFO(run.error);
  REQUIRE(run.ok);
  REQUIRE(run.captures.size() == 1);
  REQUIRE(run.eye_to_hand);
  CHECK(run.eye_to_hand->outlier_contacts == std::vector<int>{1});
  bool named = false;
  for (const auto& w : run.warnings) named = named || (w.find("contacts[1]") != std::string::npos && w.find("left out") != std::string::npos);
  CHECK(named);
  CHECK((run.calibration()->translation_mm - truth.tool_t_sensor_mm).norm() < 4.0 * run.calibration()->uncertainty->translation_mm.norm());
}

TEST_CASE("eye_to_hand: touches on one line: exit 1 naming markers to touch instead", "[runner][sim][eye_to_hand][errors]") {
  SimulatorOptions o = fixedSensorCell(33);
  o.contact_markers = {{3, 0, -1}, {3, 4, -1}, {3, 8, -1}};
  const CalibrationRun run = simulateAndRun("runner_eye_to_hand_line", o);
  CHECK_FALSE(run.ok);
  CHECK(run.exit_code == kExitNotPossible);
  CHECK_THAT(run.error, Contains("one line") && Contains("contacts[0] (marker [3, 0])") && Contains("touch also marker ["));
}

TEST_CASE("eye_to_hand: a capture whose board had moved is named: exit 1", "[runner][sim][eye_to_hand][errors]") {
  const auto dir = test::scratchDir("runner_eye_to_hand_moved");
  const auto moved = test::scratchDir("runner_eye_to_hand_moved_other");
  SimulatorOptions o = fixedSensorCell(34);
  simulateDataset(o, dir);
  o.board_offset_mm = Eigen::Vector2d(1.0, 0.0);  // the same cell with the board 1 mm along X
  simulateDataset(o, moved);
  fs::copy_file(moved / "captures" / "02_view3.pcd", dir / "captures" / "02_view3.pcd",
                fs::copy_options::overwrite_existing);
  RunOptions options;
  options.thumbnails = false;
  const CalibrationRun run = runCalibration(loadDataset(dir), {}, options);
  CHECK_FALSE(run.ok);
  CHECK(run.exit_code == kExitNotPossible);
  CHECK_THAT(run.error, Contains("capture 'view3'") && Contains("moved"));
}

TEST_CASE("eye_to_hand: on rendered cells within 1.25x of an oracle handed the true marker positions",
          "[runner][sim][eye_to_hand][accuracy]") {
  // The oracle fits the true sensor-frame positions of the touched markers (truth.yaml) to the
  // same touches; ours sees only the rendered clouds. Check error: predicted - touched over the
  // checks; working volume: the base error of base_T_sensor over x +-120, y +-100, z 300-500 mm.
  double ours_check = 0.0, oracle_check = 0.0, ours_vol = 0.0, oracle_vol = 0.0;
  int checks = 0, cells = 0;
  auto volume = [](const Eigen::Matrix3d& r, const Eigen::Vector3d& t, const Truth& truth) {
    double ss = 0.0;
    int n = 0;
    for (double x = -120.0; x <= 120.0; x += 60.0)
      for (double y = -100.0; y <= 100.0; y += 50.0)
        for (double z = 300.0; z <= 500.0; z += 50.0) {
          const Eigen::Vector3d p(x, y, z);
          ss += (r * p + t - (truth.tool_R_sensor * p + truth.tool_t_sensor_mm)).squaredNorm();
          ++n;
        }
    return ss / n;
  };
  for (std::uint64_t seed = 40; seed < 48; ++seed) {
    SimulatorOptions o = fixedSensorCell(seed);
    o.contact_count = 4;
    Truth truth;
    const CalibrationRun run = simulateAndRun("runner_eye_to_hand_oracle", o, {}, &truth);
    INFO("seed " << seed << ": " << run.error);
    REQUIRE(run.ok);
    const auto& s = *run.calibration();
    std::vector<Eigen::Vector3d> from, to;
    for (const auto& c : run.dataset.contacts) {
      from.push_back(truth.captures[0].markers[static_cast<std::size_t>(run.dataset.board.index(c.marker))].sensor_mm);
      to.push_back(c.base_mm);
    }
    const calib::RigidFit oracle = calib::fitRigidWeighted(from, to, std::vector<double>(from.size(), 1.0));
    for (const auto& c : s.checks) {
      ours_check += c.error_mm.squaredNorm();
      const Eigen::Vector3d x = truth.captures[0].markers[static_cast<std::size_t>(c.marker)].sensor_mm;
      oracle_check += (oracle.R * x + oracle.t - c.measured_mm).squaredNorm();
      ++checks;
    }
    ours_vol += volume(s.rotation, s.translation_mm, truth);
    oracle_vol += volume(oracle.R, oracle.t, truth);
    ++cells;
  }
  const double check_ratio = std::sqrt(ours_check / oracle_check), vol_ratio = std::sqrt(ours_vol / oracle_vol);
  if (test::printFigures()) {
    std::printf("FIGURE eye_to_hand rendered (%d cells 400 x 320, 3 views, 4 touches): check RMS ours %.4f oracle "
                "%.4f (%.3fx); volume RMS ours %.4f oracle %.4f (%.3fx)\n",
                cells, std::sqrt(ours_check / checks), std::sqrt(oracle_check / checks), check_ratio,
                std::sqrt(ours_vol / cells), std::sqrt(oracle_vol / cells), vol_ratio);
  }
  INFO("check ratio " << check_ratio << ", volume ratio " << vol_ratio);
  CHECK(check_ratio <= 1.25);
  CHECK(vol_ratio <= 1.25);
}
