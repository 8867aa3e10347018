// A fixed sensor (mounting: eye_to_hand) through the command line as a person uses it: `inspect`
// to see which marker is which before touching, then `batch` over cells of both mountings, and
// what each writes and prints (report.json, the annotated images, the table, the JSON lines).
#include "cli_runner.h"
#include "test_support.h"

#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/pipeline/simulator.h>
#include <gantrycal/pipeline/truth.h>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <map>
#include <cstdint>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace fs = std::filesystem;
using namespace gantrycal;
using namespace gantrycal::pipeline;
using Catch::Matchers::Contains;
using test::runCli;

namespace {

/// The demo preset as a small 400 x 320 px cell without clutter, seeded with `seed`.
SimulatorOptions smallCell(std::uint64_t seed) {
  SimulatorOptions o = simulatorPreset("demo");
  o.seed = seed;
  o.width_px = 400;
  o.height_px = 320;
  o.clutter_count = 0;
  return o;
}

/// A fixed sensor's cell: 2 views of the static board, 5 contacts of which contacts[1] reads 1 mm
/// off in base y (a bad touch), 10 checks.
fs::path fixedSensorCell(const std::string& name) {
  const auto dir = test::scratchDir(name);
  SimulatorOptions o = smallCell(21);
  o.eye_to_hand = true;
  o.views = 2;
  o.contact_count = 5;
  o.check_count = 10;
  o.contact_offsets = {{{}, 2, {0.0, 1.0, 0.0}}};
  simulateDataset(o, dir);
  return dir;
}

/// The same small cell with the sensor on the head (eye_in_hand).
fs::path headSensorCell(const std::string& name) {
  const auto dir = test::scratchDir(name);
  SimulatorOptions o = smallCell(12);
  o.check_count = 12;
  simulateDataset(o, dir);
  return dir;
}

Eigen::Vector3d vec3(const nlohmann::json& j) {
  REQUIRE(j.is_array());
  REQUIRE(j.size() == 3);
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

Eigen::Vector3d vec3(const YAML::Node& n) {
  const auto v = n.as<std::vector<double>>();
  REQUIRE(v.size() == 3);
  return {v[0], v[1], v[2]};
}

Eigen::Matrix3d mat3(const YAML::Node& n) {
  Eigen::Matrix3d m;
  REQUIRE(n.size() == 3);
  for (int r = 0; r < 3; ++r) {
    const auto row = n[r].as<std::vector<double>>();
    REQUIRE(row.size() == 3);
    for (int c = 0; c < 3; ++c) m(r, c) = row[static_cast<std::size_t>(c)];
  }
  return m;
}

double angleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / M_PI;
}

/// report.json's marker entry [r, c] as a key.
std::pair<int, int> rowCol(const nlohmann::json& marker) {
  REQUIRE(marker.is_array());
  REQUIRE(marker.size() == 2);
  return {marker[0].get<int>(), marker[1].get<int>()};
}

/// The line of `text` holding `needle` ("" when none).
std::string lineWith(const std::string& text, const std::string& needle) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.find(needle) != std::string::npos) return line;
  }
  return "";
}

}  // namespace

TEST_CASE("cli fixed sensor: inspect labels every marker of each view where the touches find it", "[cli][eye_to_hand]") {
  const auto dir = fixedSensorCell("cli_fixed_inspect");
  const Truth truth = loadTruth(dir);
  REQUIRE(truth.options.eye_to_hand);
  REQUIRE(truth.captures.size() == 2);
  const auto out = test::scratchDir("cli_fixed_inspect_out");
  const auto r = runCli("inspect " + test::shellQuote(dir.string()) + " --out " + test::shellQuote(out.string()));
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.output, Contains("capture view1") && Contains("capture view2") && Contains("63/63 markers"));
  CHECK_THAT(r.output, Contains("2 annotated images"));
  CHECK_THAT(r.output, !Contains("error"));

  const auto j = nlohmann::json::parse(readFile(out / "report.json"));
  CHECK(j["ok"] == true);
  CHECK(j["exit_code"] == 0);
  CHECK(j["warnings"].empty());
  CHECK(j["diagnostics"]["scales"]["sensor_vs_robot"].is_null());  // no robot moves to compare with
  REQUIRE(j["captures"].size() == 2);

  // Each view's markers where the truth has them: the labels are the indices the contacts name.
  std::vector<std::map<std::pair<int, int>, Eigen::Vector3d>> seen(2);
  for (std::size_t k = 0; k < 2; ++k) {
    const auto& c = j["captures"][k];
    const TruthCapture& tc = truth.captures[k];
    INFO("capture " << tc.id);
    CHECK(c["id"] == tc.id);
    CHECK(c["ok"] == true);
    CHECK(c["markers_expected"] == 63);
    CHECK(c["markers_found"] == 63);
    CHECK(c["markers_used"] == 63);
    CHECK(c["unusable"].empty());
    REQUIRE(c["markers"].size() == 63);
    std::map<std::pair<int, int>, const TruthMarkerView*> true_view;
    for (const auto& m : tc.markers) true_view[{m.marker.row, m.marker.col}] = &m;
    double worst_mm = 0.0, worst_px = 0.0;
    for (const auto& m : c["markers"]) {
      const auto rc = rowCol(m["marker"]);
      INFO("marker [" << rc.first << ", " << rc.second << "]");
      REQUIRE(true_view.count(rc) == 1);
      CHECK(m["status"] == "ok");
      CHECK(m["used"] == true);
      const Eigen::Vector3d p = vec3(m["sensor"]);
      const Eigen::Vector2d uv(m["uv"][0].get<double>(), m["uv"][1].get<double>());
      worst_mm = std::max(worst_mm, (p - true_view[rc]->sensor_mm).norm());
      worst_px = std::max(worst_px, (uv - true_view[rc]->uv_px).norm());
      seen[k][rc] = p;
    }
    CHECK(seen[k].size() == 63);  // each label once
    CHECK(worst_mm < 0.5);        // a label one off would be 15 mm off
    CHECK(worst_px < 0.5);
  }
  // The board is static: both views put every marker at the same place (within their noise).
  double apart = 0.0;
  for (const auto& [rc, p] : seen[0]) {
    REQUIRE(seen[1].count(rc) == 1);
    apart = std::max(apart, (p - seen[1][rc]).norm());
  }
  CHECK(apart < 0.5);
  // What a person does with inspect's labels: the touched markers land, through the true
  // base_T_sensor, where the TCP touched them; the bumped contacts[1] (1 mm) does not.
  REQUIRE(truth.contacts.size() == 5);
  for (std::size_t i = 0; i < truth.contacts.size(); ++i) {
    const TruthTouch& t = truth.contacts[i];
    INFO("contacts[" << i << "] " << t.marker.toString());
    REQUIRE(seen[0].count({t.marker.row, t.marker.col}) == 1);
    const Eigen::Vector3d p_base = truth.tool_R_sensor * seen[0][{t.marker.row, t.marker.col}] + truth.tool_t_sensor_mm;
    const double off = (p_base - t.base_reported_mm).norm();
    if (i == 1) {
      CHECK(off > 0.7);
    } else {
      CHECK(off < 0.4);
    }
  }

  // The annotated images: the capture's image with a used-marker ring at every marker, the
  // board region outlined, and a legend strip below.
  for (std::size_t k = 0; k < 2; ++k) {
    const fs::path png = out / (std::string(k == 0 ? "00_" : "01_") + truth.captures[k].id + ".png");
    INFO(png);
    REQUIRE(fs::is_regular_file(png));
    const cv::Mat img = cv::imread(png.string(), cv::IMREAD_COLOR);
    REQUIRE(!img.empty());
    CHECK(img.cols == 400);
    CHECK(img.rows > 320);  // the legend below the 320 rows of the image
    auto used = [&](int u, int v) {  // the ring colour, BGR (255, 160, 0), blended at its edges
      const cv::Vec3b px = img.at<cv::Vec3b>(v, u);
      return px[0] - px[2] > 100 && px[0] - px[1] > 40;
    };
    auto region = [&](int u, int v) {  // the outline, BGR (0, 200, 0)
      const cv::Vec3b px = img.at<cv::Vec3b>(v, u);
      return px[1] - px[0] > 100 && px[1] - px[2] > 100;
    };
    int ringed = 0;
    for (const auto& m : j["captures"][k]["markers"]) {
      const int u0 = static_cast<int>(std::lround(m["uv"][0].get<double>()));
      const int v0 = static_cast<int>(std::lround(m["uv"][1].get<double>()));
      bool found = false;
      for (int v = std::max(0, v0 - 6); v <= std::min(319, v0 + 6) && !found; ++v) {
        for (int u = std::max(0, u0 - 6); u <= std::min(399, u0 + 6) && !found; ++u) found = used(u, v);
      }
      ringed += found ? 1 : 0;
    }
    CHECK(ringed == 63);
    int outline = 0, stray = 0;
    for (int v = 0; v < 320; ++v) {
      for (int u = 0; u < 400; ++u) {
        outline += region(u, v) ? 1 : 0;
        // far from the board (its markers span u 120..280, v 100..220 at this view) nothing is drawn
        stray += (u < 40 || u > 360) && (v < 30 || v > 290) && used(u, v) ? 1 : 0;
      }
    }
    CHECK(outline > 400);  // the region's perimeter, ~2 px wide
    CHECK(stray == 0);
  }
}

TEST_CASE("cli fixed sensor: batch names base_T_sensor beside an eye_in_hand cell's tool_T_sensor", "[cli][eye_to_hand]") {
  const auto fixed = fixedSensorCell("cli_fixed_batch_fixed");
  const auto head = headSensorCell("cli_fixed_batch_head");
  const Truth truth = loadTruth(fixed);
  const auto out = test::scratchDir("cli_fixed_batch_out");
  const auto r = runCli("batch " + test::shellQuote(fixed.string()) + " " + test::shellQuote(head.string()) +
                        " --out-root " + test::shellQuote(out.string()) + " --jsonl " +
                        test::shellQuote((out / "runs.jsonl").string()) + " --junit " +
                        test::shellQuote((out / "junit.xml").string()));
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.output, Contains("2 passed, 0 failed"));
  // The table: one row per dataset, exit 0 and PASS, its check figures.
  const std::string row = lineWith(r.output, fixed.string() + " ");
  INFO("the fixed sensor's row: " << row);
  REQUIRE(!row.empty());
  std::istringstream cells(row.substr(row.find(fixed.string()) + fixed.string().size()));
  int exit_code = -1;
  std::string verdict;
  double mean = 0, max = 0, tolerance = 0;
  cells >> exit_code >> verdict >> mean >> max >> tolerance;
  CHECK(exit_code == 0);
  CHECK(verdict == "PASS");
  CHECK(mean > 0.0);
  CHECK(mean <= max);
  CHECK(max <= tolerance);
  CHECK(tolerance < 0.5);

  // The JSON lines, in the order given: each names its transform.
  const std::string lines = readFile(out / "runs.jsonl");
  std::vector<nlohmann::json> runs;
  std::istringstream in(lines);
  for (std::string line; std::getline(in, line);) runs.push_back(nlohmann::json::parse(line));
  REQUIRE(runs.size() == 2);
  const auto& f = runs[0];
  CHECK(f["dataset"] == fixed.string());
  CHECK(f["ok"] == true);
  CHECK(f["exit_code"] == 0);
  CHECK(f["transform"] == "base_T_sensor");
  CHECK(runs[1]["transform"] == "tool_T_sensor");
  CHECK(f["verdict"]["state"] == "pass");
  CHECK(f["verdict"]["pass"] == true);
  CHECK(f["verdict"]["checks"] == 10);
  CHECK(f["verdict"]["checks_outside"] == 0);
  CHECK(f["best_effort"] == false);
  CHECK(std::abs(f["check_mean_mm"].get<double>() - mean) < 1e-4);  // the table's figures
  CHECK(std::abs(f["check_max_mm"].get<double>() - max) < 1e-4);

  // The line's translation is calibration.yaml's base_T_sensor, and that is the truth's.
  const fs::path cal_dir = f["out"].get<std::string>();
  const YAML::Node cal = YAML::LoadFile((cal_dir / "calibration.yaml").string());
  CHECK(cal["mounting"].as<std::string>() == "eye_to_hand");
  CHECK(cal["transform"].as<std::string>() == "base_T_sensor");
  const Eigen::Vector3d t = vec3(f["translation"]);
  CHECK((t - vec3(cal["translation"])).norm() < 1e-6);
  const Eigen::Vector3d sigma = vec3(cal["uncertainty"]["translation_mm"]);
  const double sigma_deg = cal["uncertainty"]["rotation_deg"].as<double>();
  for (int a = 0; a < 3; ++a) {
    INFO("axis " << a << ": " << t(a) << " against the truth's " << truth.tool_t_sensor_mm(a) << ", 1 sigma " << sigma(a));
    CHECK(sigma(a) > 0.0);
    CHECK(std::abs(t(a) - truth.tool_t_sensor_mm(a)) < 4.0 * sigma(a) + 0.02);
  }
  const double turn = angleDeg(mat3(cal["rotation"]), truth.tool_R_sensor);
  INFO("rotation " << turn << " deg from the truth, 1 sigma " << sigma_deg);
  CHECK(turn < 4.0 * sigma_deg + 0.005);

  // The dataset's own report: the bumped touch named and left out, the fixed sensor's report.html.
  const auto report = nlohmann::json::parse(readFile(cal_dir / "report.json"));
  CHECK(report["ok"] == true);
  CHECK(report["verdict"]["state"] == "pass");
  bool named = false;
  for (const auto& w : report["warnings"]) {
    const std::string text = w.get<std::string>();
    named = named || (text.find("contacts[1] (marker ") != std::string::npos && text.find("left out") != std::string::npos);
  }
  CHECK(named);
  const std::string html = readFile(cal_dir / "report.html");
  CHECK_THAT(html, Contains("base_T_sensor") && Contains("Fixed sensor"));
  CHECK_THAT(readFile(out / "junit.xml"), Contains("tests=\"2\"") && Contains("failures=\"0\""));
}
