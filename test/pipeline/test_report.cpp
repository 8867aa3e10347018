// Report writers: calibration.yaml and report.json as docs/outputs.md defines them, the verdict,
// report.html (escaping, figures, size), and all-or-nothing writing.
#include "cli_runner.h"
#include "test_support.h"

#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/pipeline/report.h>
#include <gantrycal/pipeline/simulator.h>

#include <Eigen/Geometry>
#include <yaml-cpp/yaml.h>

#include <fstream>

namespace fs = std::filesystem;
using namespace gantrycal;
using namespace gantrycal::pipeline;
using Catch::Matchers::Contains;

namespace {

/// A run as the runner would leave it, without running anything.
CalibrationRun fakeRun(bool ok) {
  CalibrationRun run;
  run.dataset.file = "/data/cell/dataset.yaml";
  run.dataset.board.rows = 7;
  run.dataset.board.cols = 9;
  run.dataset.board.spacing_mm = 15;
  for (const char* id : {"origin", "x", "y <&>"}) {
    CaptureSpec spec;
    spec.id = id;
    spec.cloud = std::string("/data/cell/") + id + ".pcd";
    run.dataset.captures.push_back(spec);
    CaptureResult c;
    c.index = static_cast<int>(run.captures.size());
    c.id = id;
    c.ok = true;
    c.markers_found = 1;
    c.markers_expected = 63;
    c.plane_rms_mm = 0.05;
    filters::PointMarker m;
    m.x = 1; m.y = 2; m.z = 400; m.u = 10.5f; m.v = 20.25f; m.row = 6; m.col = 0; m.id = 54; m.weight = 1;
    m.status = 0;
    c.markers.push_back(m);
    filters::PointMarker hole = m;  // found in the image, no depth under it: left out
    hole.x = hole.y = hole.z = std::nanf("");
    hole.row = 0; hole.col = 8; hole.id = 8;
    hole.status = 1;
    c.markers.push_back(hole);
    c.markers_found = 2;
    run.captures.push_back(c);
  }
  calib::SolveResult s;
  s.status = ok ? calib::Status::ok : calib::Status::no_contact_consensus;
  s.message = ok ? "" : "contact 0 (marker [6, 0]) disagrees";  // named by the solve (datasetNaming)
  s.rotation = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  s.translation_mm = {48.3, -31.7, 62.4};
  calib::Uncertainty u;
  u.rotation_deg = 0.004;
  u.translation_mm = {0.01, 0.01, 0.02};
  s.uncertainty = u;
  calib::ContactResult contact;
  contact.marker = 54;
  contact.inlier = true;
  contact.residual_norm_mm = 0.02;
  s.contacts.push_back(contact);
  calib::CheckResult check;
  check.marker = 31;
  check.captures = 3;
  check.error_mm = {0.02, -0.02, 0.01};
  check.error_norm_mm = 0.03;
  check.predicted_sigma_mm = {0.005, 0.005, 0.01};
  check.expected_error_mm = 0.04;
  s.checks.push_back(check);
  s.check_mean_mm = 0.03;
  s.check_max_mm = 0.03;
  s.check_expected_mm = 0.04;
  run.eye_in_hand = s;
  run.ok = ok;
  run.exit_code = ok ? kExitOk : kExitNotPossible;
  run.error = ok ? "" : "contact 1 disagrees";
  run.refusal = ok ? "" : "no_contact_consensus";
  run.timings_s = {{"load", 0.1}, {"total", 0.2}};
  run.warnings = {"a <warning>"};
  return run;
}

}  // namespace

TEST_CASE("calibration.yaml holds the transform in every documented form, consistently", "[report]") {
  const CalibrationRun run = fakeRun(true);
  const YAML::Node y = YAML::Load(calibrationYaml(run));
  CHECK(y["format"].as<std::string>() == "gantrycal-calibration/1");
  CHECK(y["mounting"].as<std::string>() == "eye_in_hand");
  CHECK(y["transform"].as<std::string>() == "tool_T_sensor");
  CHECK(y["units"].as<std::string>() == "mm");
  Eigen::Matrix3d r;
  Eigen::Matrix4d m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = y["rotation"][i][j].as<double>();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) m(i, j) = y["matrix"][i][j].as<double>();
  CHECK((r - run.eye_in_hand->rotation).norm() < 1e-10);
  CHECK((m.topLeftCorner<3, 3>() - r).norm() < 1e-10);
  CHECK((m.topRightCorner<3, 1>() - run.eye_in_hand->translation_mm).norm() < 1e-10);
  CHECK(m.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1)));
  const Eigen::Quaterniond q(y["quaternion_xyzw"][3].as<double>(), y["quaternion_xyzw"][0].as<double>(),
                             y["quaternion_xyzw"][1].as<double>(), y["quaternion_xyzw"][2].as<double>());
  CHECK((q.toRotationMatrix() - r).norm() < 1e-9);
  CHECK(y["translation"][2].as<double>() == Approx(62.4));
  CHECK(y["uncertainty"]["rotation_deg"].as<double>() == Approx(0.004));
  CHECK(y["uncertainty"]["translation_mm"][2].as<double>() == Approx(0.02));
  CHECK(y["dataset"].as<std::string>() == "/data/cell/dataset.yaml");
  CHECK(y["created"].as<std::string>().size() == 20);
}

TEST_CASE("report.json carries the fields of docs/outputs.md", "[report]") {
  const auto j = reportJson(fakeRun(true));
  CHECK(j["format"] == "gantrycal-report/1");
  CHECK(j["ok"] == true);
  CHECK(j["calibration"]["translation"][0] == Approx(48.3));
  REQUIRE(j["captures"].size() == 3);
  const auto& c = j["captures"][0];
  CHECK(c["id"] == "origin");
  CHECK(c["markers_found"] == 2);
  CHECK(c["markers_used"] == 1);
  CHECK(c["markers"][1]["used"] == false);  // found in the image, no depth under it
  CHECK(c["board_plane_rms_mm"] == Approx(0.05));
  CHECK(c["markers"][0]["marker"] == nlohmann::json::array({6, 0}));
  CHECK(c["markers"][0]["uv"][1] == Approx(20.25));
  CHECK(c["markers"][0]["sensor"][2] == Approx(400));
  CHECK(c["markers"][0]["used"] == true);
  CHECK(j["contacts"][0]["marker"] == nlohmann::json::array({6, 0}));
  CHECK(j["contacts"][0]["inlier"] == true);
  CHECK(j["checks"][0]["marker"] == nlohmann::json::array({3, 4}));
  CHECK(j["summary"]["check_mean_mm"] == Approx(0.03));
  CHECK(j["rotation_fit"].contains("residual_rms_mm"));
  CHECK(j["rotation_fit"]["outliers"].is_array());
  CHECK(j["warnings"][0] == "a <warning>");
  CHECK(j["timings_s"]["total"] == Approx(0.2));
  CHECK(j["config"]["interpolate"]["method"] == "ray_plane");

  const auto failed = reportJson(fakeRun(false));
  CHECK(failed["ok"] == false);
  CHECK(failed["error"] == "contact 1 disagrees");
  CHECK(failed["calibration"].is_null());
  CHECK(failed["solve"]["message"] == "contact 0 (marker [6, 0]) disagrees");
}

TEST_CASE("report.html is self-contained and escapes all text", "[report]") {
  const std::string html = reportHtml(fakeRun(true));
  CHECK_THAT(html, Contains("<!DOCTYPE html>") && Contains("<svg"));
  CHECK_THAT(html, Contains("y &lt;&amp;&gt;"));
  CHECK_THAT(html, Contains("a &lt;warning&gt;"));
  CHECK(html.find("y <&>") == std::string::npos);
  CHECK(html.find("src='http") == std::string::npos);  // nothing loaded from elsewhere
  CHECK(htmlEscape("<a href=\"x\">'") == "&lt;a href=&quot;x&quot;&gt;&#39;");
}

TEST_CASE("verdict: PASS within the tolerance, FAIL beyond it naming the worst check, the rule stated", "[report]") {
  CalibrationRun run = fakeRun(true);
  Verdict v = runVerdict(run);
  CHECK(v.state == Verdict::State::pass);
  CHECK(v.tolerance_mm == Approx(kDefaultToleranceFactor * 0.04));
  CHECK_THAT(v.tolerance_rule, Contains("3 x the checks' expected error 0.0400 mm"));
  CHECK_THAT(v.reason, Contains("All 1 checks are within") && Contains("[3, 4]"));
  CHECK(v.checks_seen == 1);
  CHECK(v.checks_outside == 0);

  run.config.report.tolerance_mm = 0.025;  // --tolerance 0.025
  v = runVerdict(run);
  CHECK(v.state == Verdict::State::fail);
  CHECK(v.tolerance_mm == Approx(0.025));
  CHECK(v.tolerance_rule == "--tolerance 0.025 mm");
  CHECK(v.checks_outside == 1);
  CHECK_THAT(v.reason, Contains("1 of 1 checks are outside the tolerance of 0.0250 mm") && Contains("marker [3, 4]") &&
                           Contains("0.0300 mm"));
  CHECK(std::string(verdictLabel(v.state)) == "FAIL");
  const auto j = reportJson(run);
  CHECK(j["verdict"]["pass"] == false);
  CHECK(j["verdict"]["state"] == "fail");
  CHECK(j["verdict"]["tolerance_mm"] == Approx(0.025));
  CHECK(j["verdict"]["reason"] == v.reason);
  CHECK(j["verdict"]["checks_outside"] == 1);
  const std::string html = reportHtml(run);
  CHECK_THAT(html, Contains("class='big'>FAIL</p>") && Contains("v-fail"));
  CHECK(html.find("id='verdict'") < html.find("id='summary'"));  // at the top
  CHECK_THAT(html, Contains("bad'>outside"));
}

TEST_CASE("verdict: not verified without checks, without a seen check or without any tolerance", "[report][errors]") {
  CalibrationRun run = fakeRun(true);
  run.eye_in_hand->checks.clear();
  Verdict v = runVerdict(run);
  CHECK(v.state == Verdict::State::not_verified);
  CHECK_FALSE(v.pass());
  CHECK_THAT(v.reason, Contains("no checks") && Contains("checks: in dataset.yaml"));
  CHECK(std::string(verdictLabel(v.state)) == "NOT VERIFIED");
  auto j = reportJson(run);
  CHECK(j["verdict"]["pass"] == false);
  CHECK(j["verdict"]["state"] == "not_verified");
  CHECK_THAT(reportHtml(run), Contains("NOT VERIFIED") && Contains("v-not_verified") && Contains("No checks in this dataset"));

  run = fakeRun(true);
  run.eye_in_hand->checks[0].captures = 0;  // its marker is seen nowhere
  v = runVerdict(run);
  CHECK(v.state == Verdict::State::not_verified);
  CHECK_THAT(v.reason, Contains("none of the 1 checks' markers is seen"));

  run = fakeRun(true);
  run.eye_in_hand->check_expected_mm = 0;  // e.g. a method without uncertainty, and no --tolerance
  v = runVerdict(run);
  CHECK(v.state == Verdict::State::not_verified);
  CHECK(v.tolerance_mm == 0);
  CHECK_THAT(v.reason, Contains("--tolerance MM"));
  CHECK(reportJson(run)["verdict"]["tolerance_mm"].is_null());
  run.config.report.tolerance_mm = 0.5;
  CHECK(runVerdict(run).state == Verdict::State::pass);

  // A failed run fails, whatever its checks, and says why.
  run = fakeRun(false);
  v = runVerdict(run);
  CHECK(v.state == Verdict::State::fail);
  CHECK_THAT(v.reason, Contains("The calibration failed") && Contains("contact 1 disagrees"));
  j = reportJson(run);
  CHECK(j["verdict"]["pass"] == false);
  CHECK(j["verdict"]["state"] == "fail");
  run.eye_in_hand.reset();  // failed before the solve: the verdict is still there
  CHECK(reportJson(run)["verdict"]["state"] == "fail");
}

TEST_CASE("verdict: the tolerance is a pipeline parameter, echoed in the configuration", "[report]") {
  PipelineConfig config;
  CHECK(config.report.tolerance_mm == 0);
  config.set("report.tolerance_mm=0.2");
  CHECK(config.report.tolerance_mm == Approx(0.2));
  CHECK(config.values()["report"]["tolerance_mm"] == "0.2");
  CHECK_THROWS_AS(config.set("report.tolerance_mm=-1"), ConfigError);
  // --tolerance on the command line: a positive number of mm, nothing else.
  CHECK(checkToleranceText("0.2").empty());
  CHECK(checkToleranceText("1e-3").empty());
  for (const char* bad : {"0", "-1", "abc", "0.2mm", "", "nan", "inf", "1e400"}) {
    INFO(bad);
    CHECK_THAT(checkToleranceText(bad), Contains("positive number of mm"));
  }
  // A typo's exponent (issue 26): no check could ever fail such a tolerance.
  CHECK_THAT(checkToleranceText("1e300"), Contains("beyond any gantry cell") && Contains("check the value"));
  CHECK_THROWS_WITH(config.set("report.tolerance_mm=1e300"), Contains("beyond any gantry cell"));
  const auto r = test::runCli("calibrate " + (test::sourceDir() / "samples" / "demo").string() + " --tolerance -1");
  CHECK(r.code == 2);
  CHECK_THAT(r.output, Contains("--tolerance takes a positive number of mm") && Contains("'-1'"));
}

TEST_CASE("report.html carries every figure, names the markers left out and escapes text in figures", "[report]") {
  CalibrationRun run = fakeRun(true);
  run.dataset.captures[2].robot_mm = {60, 0, 0};
  const std::string html = reportHtml(run);
  for (const char* id : {"verdict", "summary", "checks", "checks-axes", "captures", "cap0", "cap0-residuals",
                         "cap2-residuals", "residuals", "marker-rms", "contacts", "moves", "robot-xy", "robot-xz",
                         "gantry-axes", "config"}) {
    INFO(id);
    CHECK_THAT(html, Contains(std::string("id='") + id + "'"));
  }
  // The marker without depth is crossed on the board map, named on hover and listed for print.
  CHECK_THAT(html, Contains("<title>marker [0, 8]: left out, ") && Contains("left out: [0, 8] "));
  CHECK_THAT(html, Contains("<title>marker [6, 0]: "));
  // Capture ids in the robot views' labels and titles are escaped too.
  CHECK_THAT(html, Contains("capture &#39;y &lt;&amp;&gt;&#39;: robot"));
  CHECK(html.find("y <&>") == std::string::npos);
  // Nothing from the network, no script; responsive and printable.
  CHECK(html.find("http") == std::string::npos);
  CHECK(html.find("<script") == std::string::npos);
  CHECK(html.find("url(http") == std::string::npos);
  CHECK_THAT(html, Contains("name='viewport'") && Contains("@media print") && Contains("@page{size:A4") &&
                       Contains("viewBox="));
  CHECK(html.find("<!-- ") == std::string::npos);
}

TEST_CASE("report.html of three 1280 x 1024 captures stays under 3 MB with readable pictures", "[report]") {
  const auto dir = test::scratchDir("report_size");
  SimulatorOptions o = simulatorPreset("good");
  REQUIRE(o.width_px == 1280);
  REQUIRE(o.height_px == 1024);
  const SimulationResult sim = simulateDataset(o, dir);
  REQUIRE(sim.dataset.captures.size() == 3);
  RunOptions options;
  options.thumbnail_width_px = kReportPictureWidthPx;
  const CalibrationRun run = runCalibration(loadDataset(dir), PipelineConfig{}, options);
  REQUIRE(run.ok);
  for (const auto& c : run.captures) CHECK_FALSE(c.thumbnail_jpeg.empty());
  const std::string html = reportHtml(run);
  CHECK(html.size() < 3u * 1000 * 1000);
  std::size_t pictures = 0;
  for (std::size_t at = html.find("data:image/jpeg;base64,"); at != std::string::npos;
       at = html.find("data:image/jpeg;base64,", at + 1)) {
    ++pictures;
  }
  CHECK(pictures == 3);
  CHECK(runVerdict(run).state == Verdict::State::pass);
  if (test::printFigures()) std::printf("FIGURE report.html of 3 x 1280 x 1024: %zu bytes\n", html.size());
}

TEST_CASE("batch: a FAIL verdict is a failed row, no checks is NOT VERIFIED (JUnit skipped), in every output",
          "[report][cli]") {
  const auto dir = test::scratchDir("report_batch_verdict");
  Dataset no_checks = loadDataset(test::sourceDir() / "samples" / "demo");
  no_checks.checks.clear();
  fs::create_directories(dir / "no_checks");
  saveDataset(no_checks, dir / "no_checks" / "dataset.yaml");
  const std::string demo = (test::sourceDir() / "samples" / "demo").string();
  const auto r = test::runCli("batch " + demo + " " + (dir / "no_checks").string() + " --out-root " +
                              (dir / "out").string() + " --tolerance 0.001 --jsonl " + (dir / "runs.jsonl").string() +
                              " --junit " + (dir / "junit.xml").string());
  INFO(r.output);
  CHECK(r.code == 1);  // the demo calibrated, but its checks are beyond 0.001 mm
  CHECK_THAT(r.output, Contains("verdict") && Contains("FAIL: 16 of 16 checks are outside the tolerance") &&
                           Contains("NOT VERIFIED") && Contains("1 passed, 1 failed"));
  const std::string lines = readFile(dir / "runs.jsonl");
  const auto first = nlohmann::json::parse(lines.substr(0, lines.find('\n')));
  const auto second = nlohmann::json::parse(lines.substr(lines.find('\n') + 1));
  CHECK(first["ok"] == true);
  CHECK(first["verdict"]["state"] == "fail");
  CHECK(first["verdict"]["tolerance_mm"] == Approx(0.001));
  CHECK(second["verdict"]["state"] == "not_verified");
  CHECK(second["verdict"]["pass"] == false);
  const std::string junit = readFile(dir / "junit.xml");
  CHECK_THAT(junit, Contains("failures=\"1\"") && Contains("skipped=\"1\"") && Contains(">verdict FAIL</failure>") &&
                        Contains("<skipped message=\"Not verified: the dataset has no checks"));

  const auto pass = test::runCli("batch " + demo + " --out-root " + (dir / "out_pass").string());
  CHECK(pass.code == 0);
  CHECK_THAT(pass.output, Contains("PASS") && Contains("1 passed, 0 failed"));
}

TEST_CASE("annotateCapture: a legend strip below the image, none below one too narrow for it, never a throw",
          "[report][errors]") {
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{640, 512}, {1280, 1024}, {200, 40}, {8, 6}, {1, 1}}) {
    INFO(w << " x " << h);
    cv::Mat image(h, w, CV_32FC1, cv::Scalar(0.5f));
    pcl::PointCloud<pcl::PointXYZ> cloud(static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h),
                                         pcl::PointXYZ(0, 0, 400));
    cloud.points[static_cast<std::size_t>(h - 1) * static_cast<std::size_t>(w)].z = std::nanf("");  // a hole: red
    CaptureResult result;
    result.region_polygon = {{0, 0}, {w - 1.0f, 0}, {w - 1.0f, h - 1.0f}};
    filters::PointMarker m;
    m.u = w / 2.0f; m.v = h / 2.0f; m.row = 0; m.col = 0; m.id = 0;
    m.x = m.y = m.z = std::nanf("");  // found, not usable: magenta
    result.markers.push_back(m);
    cv::Mat out;
    REQUIRE_NOTHROW(out = annotateCapture(image, cloud, result));
    REQUIRE(out.type() == CV_8UC3);
    CHECK(out.cols == w);
    if (w >= 160) {
      CHECK(out.rows > h);  // the legend below
    } else {
      CHECK(out.rows == h);
    }
    if (h > 1) {
      const cv::Vec3b hole = out.at<cv::Vec3b>(h - 1, 0);  // bottom left, off the region's outline
      CHECK(int(hole[2]) > int(hole[1]));
    }
  }
  CHECK(annotateCapture(cv::Mat(), pcl::PointCloud<pcl::PointXYZ>(), CaptureResult()).empty());
}

TEST_CASE("annotateCapture at a zoom: the marks drawn on the shrunk image where their pixels went",
          "[report]") {
  const int w = 1280, h = 1024;
  cv::Mat image(h, w, CV_8UC1, cv::Scalar(128));
  pcl::PointCloud<pcl::PointXYZ> cloud(w, h, pcl::PointXYZ(0, 0, 400));
  for (int v = 900; v < 1000; ++v)  // a 100 x 100 hole: red
    for (int u = 100; u < 200; ++u) cloud.points[static_cast<std::size_t>(v) * w + u].z = std::nanf("");
  cloud.points[static_cast<std::size_t>(10) * w + 1000].z = std::nanf("");  // one pixel: averaged away
  CaptureResult result;
  filters::PointMarker m;
  m.u = 800.0f; m.v = 300.0f; m.row = 0; m.col = 0; m.id = 0;
  m.x = m.y = m.z = std::nanf("");  // found, not usable: magenta
  result.markers.push_back(m);
  const cv::Mat full = annotateCapture(image, cloud, result);
  const cv::Mat half = annotateCapture(image, cloud, result, 0.5);
  REQUIRE(half.type() == CV_8UC3);
  CHECK(half.cols == w / 2);
  CHECK(half.rows > h / 2);  // the legend below, drawn at the picture's own width
  CHECK(half.rows < full.rows);
  const cv::Vec3b hole = half.at<cv::Vec3b>(475, 75);
  CHECK(int(hole[2]) > int(hole[1]) + 40);
  const cv::Vec3b speck = half.at<cv::Vec3b>(5, 500);
  CHECK(int(speck[2]) == int(speck[1]));  // grey: one hole pixel of four is not a hole
  // The marker's circle (radius 4 x 640 / 640 px) around (400, 150) on the shrunk picture.
  int magenta = 0;
  for (int v = 140; v <= 160; ++v)
    for (int u = 390; u <= 410; ++u) {
      const cv::Vec3b p = half.at<cv::Vec3b>(v, u);
      magenta += p[0] > 200 && p[2] > 200 && p[1] < 100;
    }
  CHECK(magenta > 5);
  CHECK(annotateCapture(image, cloud, result, 1.0).size() == full.size());
  CHECK(annotateCapture(image, cloud, result, 2.0).size() == full.size());  // never enlarged
}

TEST_CASE("writeOutputs: all on success, on failure only report.json, an earlier calibration.yaml untouched",
          "[report]") {
  const auto dir = test::scratchDir("outputs");
  writeOutputs(fakeRun(true), dir, true);
  CHECK(fs::exists(dir / "calibration.yaml"));
  CHECK(fs::exists(dir / "report.json"));
  CHECK(fs::exists(dir / "report.html"));
  const std::string before = readFile(dir / "calibration.yaml");
  writeOutputs(fakeRun(false), dir, true);
  CHECK(readFile(dir / "calibration.yaml") == before);
  CHECK(nlohmann::json::parse(readFile(dir / "report.json"))["ok"] == false);

  const auto blocked = test::scratchDir("outputs_blocked");
  writeFileAtomically(blocked / "file", "x");
  CHECK_THROWS_WITH(writeOutputs(fakeRun(true), blocked / "file" / "out", true),
                    Contains("cannot create the output folder") && Contains("--out"));
}

TEST_CASE("writeOutputs: a failed run writes its refusal page over an earlier report.html, text that is not UTF-8 is "
          "replaced",
          "[report][errors]") {
  const auto dir = test::scratchDir("outputs_stale_html");
  writeOutputs(fakeRun(true), dir, true);
  REQUIRE(fs::exists(dir / "report.html"));
  const std::string before = readFile(dir / "calibration.yaml");
  writeOutputs(fakeRun(false), dir, true);
  // The earlier success's page is replaced by the refusal's: its code and cause on top, no
  // transform, no verdict, nothing that reads as a result (issue 26).
  const std::string html = readFile(dir / "report.html");
  CHECK_THAT(html, Contains("<p class='big'>REFUSED</p>"));
  CHECK_THAT(html, Contains("refusal <code>no_contact_consensus</code>"));
  CHECK_THAT(html, Contains("contact 1 disagrees"));
  CHECK_THAT(html, Contains("No calibration.yaml was written"));
  CHECK_THAT(html, !Contains("tool_T_sensor (p_tool"));
  CHECK_THAT(html, !Contains("quaternion xyzw"));
  CHECK_THAT(html, !Contains("class='verdict v-pass'"));
  CHECK_THAT(html, Contains("<h3>capture origin</h3>"));  // what the run saw
  CHECK_THAT(html, !Contains("named by the refusal"));    // this refusal names no capture
  {
    // A refusal that blames a capture (its message starts with it) marks its card and links it
    // from the banner; a capture the message names only as a reference is not marked.
    CalibrationRun named = fakeRun(false);
    named.error = "capture 'x': from capture 'origin' the board moved 59.99 mm, the robot says 3030.00 mm: the robot "
                  "position of capture 'x' is off by about 2970.01 mm; check its robot position";
    const std::string page = reportHtml(named);
    CHECK_THAT(page, Contains("Named by the refusal, marked below: <a href='#cap1'>capture x</a>."));
    CHECK_THAT(page, Contains("<div id='cap1' class='card fail named'><h3>capture x <span class='badge'>named by the "
                              "refusal</span></h3>"));
    CHECK_THAT(page, Contains("<div id='cap0' class='card ok'><h3>capture origin</h3>"));
  }
  const auto refusal = nlohmann::json::parse(readFile(dir / "report.json"))["refusal"];
  CHECK(refusal["code"] == "no_contact_consensus");
  CHECK(refusal["docs"] == "docs/refusals.md#no_contact_consensus");
  CHECK(readFile(dir / "calibration.yaml") == before);
  writeOutputs(fakeRun(true), dir, false);  // html off: an old report.html would be stale too
  CHECK_FALSE(fs::exists(dir / "report.html"));

  // A Latin-1 path in a message (0xE9 is not UTF-8 on its own) is written, not thrown.
  CalibrationRun run = fakeRun(false);
  run.error = "capture 'x': /data/caf\xE9/00.pcd: truncated";
  REQUIRE_NOTHROW(writeOutputs(run, dir, true));
  const auto j = nlohmann::json::parse(readFile(dir / "report.json"));
  CHECK(j["ok"] == false);
  CHECK_THAT(j.dump(), Contains("caf\xEF\xBF\xBD/00.pcd"));  // U+FFFD in place of the byte
}
