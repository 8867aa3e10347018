// Report writers: calibration.yaml and report.json as docs/outputs.md defines them, report.html
// escaping, and all-or-nothing writing.
#include "test_support.h"

#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/pipeline/report.h>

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
    run.captures.push_back(c);
  }
  calib::SolveResult s;
  s.status = ok ? calib::Status::ok : calib::Status::no_contact_consensus;
  s.message = ok ? "" : "contact 0 (marker [6, 0]) disagrees";  // named by the solve (datasetNaming)
  s.tool_R_sensor = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  s.tool_t_sensor_mm = {48.3, -31.7, 62.4};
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
  check.error_norm_mm = 0.03;
  s.checks.push_back(check);
  s.check_mean_mm = 0.03;
  s.check_max_mm = 0.03;
  run.solve = s;
  run.ok = ok;
  run.exit_code = ok ? kExitOk : kExitNotPossible;
  run.error = ok ? "" : "contact 1 disagrees";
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
  CHECK((r - run.solve->tool_R_sensor).norm() < 1e-10);
  CHECK((m.topLeftCorner<3, 3>() - r).norm() < 1e-10);
  CHECK((m.topRightCorner<3, 1>() - run.solve->tool_t_sensor_mm).norm() < 1e-10);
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
  CHECK(c["markers_found"] == 1);
  CHECK(c["markers_used"] == 1);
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

TEST_CASE("writeOutputs: a failed run leaves no report.html of an earlier run, text that is not UTF-8 is replaced",
          "[report][errors]") {
  const auto dir = test::scratchDir("outputs_stale_html");
  writeOutputs(fakeRun(true), dir, true);
  REQUIRE(fs::exists(dir / "report.html"));
  const std::string before = readFile(dir / "calibration.yaml");
  writeOutputs(fakeRun(false), dir, true);
  CHECK_FALSE(fs::exists(dir / "report.html"));  // it described the earlier success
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
