// report.html in a real browser (issue 16): samples/demo is calibrated by the command line, its
// report.html rendered by headless Chromium (Debian's `chromium`, installed by scripts/setup as a
// test dependency). A test fails on any console message (an error of the page, a resource that
// did not load: the page has no script, so it has nothing to log) or a figure missing from the
// rendered DOM, and keeps the screenshots in the build tree (test_scratch/browser_*) for a person
// to look at. Where Chromium is absent the tests say GANTRYCAL SKIPPED and ctest skips them.
#include "cli_runner.h"
#include "test_support.h"

#include <gantrycal/pipeline/file_io.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <tuple>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace gantrycal;
using Catch::Matchers::Contains;

namespace {

/// Output of a shell command (stdout only), and its exit status.
std::pair<int, std::string> shell(const std::string& command) {
  std::string out;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return {-1, out};
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof(buf), pipe)) out.append(buf, n);
  const int status = ::pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

/// The Chromium binary on PATH, nullopt when there is none.
std::optional<std::string> findChromium() {
  for (const char* name : {"chromium", "chromium-browser"}) {
    auto [code, out] = shell(std::string("command -v ") + name + " 2>/dev/null");
    while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
    if (code == 0 && !out.empty()) return out;
  }
  return std::nullopt;
}

#define GANTRYCAL_REQUIRE_CHROMIUM(var)                                                                    \
  const std::optional<std::string> var = findChromium();                                                   \
  if (!var) {                                                                                              \
    WARN("GANTRYCAL SKIPPED: chromium not found on PATH; install it with scripts/setup (Debian: chromium)"); \
    SUCCEED();                                                                                             \
    return;                                                                                                \
  }

/// What one headless run of Chromium gave.
struct Render {
  int code = -1;
  std::string dom;                    ///< --dump-dom: the DOM after loading
  std::vector<std::string> console;   ///< the page's console messages (none expected)
  std::string log;                    ///< Chromium's whole stderr, for the failure message
};

/// Common flags: no sandbox (root in CI containers), no GPU, a profile of its own below `scratch`,
/// and every host name unresolvable, so that anything the page would fetch from the network fails
/// and shows up as a console message.
std::string chromiumCommand(const std::string& chromium, const fs::path& scratch) {
  return "timeout 120 " + test::shellQuote(chromium) +
         " --headless --disable-gpu --no-sandbox --disable-dev-shm-usage --no-first-run --hide-scrollbars"
         " --disable-extensions"
         " --host-resolver-rules='MAP * ~NOTFOUND' --user-data-dir=" +
         test::shellQuote((scratch / "profile").string());
}

/// Loads `page`, dumps its DOM and collects the console messages from Chromium's log.
Render renderDom(const std::string& chromium, const fs::path& page, const fs::path& scratch) {
  const fs::path log_file = scratch / "chromium.log";
  const std::string command = chromiumCommand(chromium, scratch) +
                              " --enable-logging=stderr --v=0 --virtual-time-budget=3000 --dump-dom " +
                              test::shellQuote("file://" + fs::absolute(page).string()) + " 2>" +
                              test::shellQuote(log_file.string());
  Render r;
  std::tie(r.code, r.dom) = shell(command);
  r.log = pipeline::readFile(log_file);
  std::istringstream lines(r.log);
  for (std::string line; std::getline(lines, line);) {
    // Chromium logs each console message of a page as "...:CONSOLE(line)] "message", source: ...".
    if (line.find(":CONSOLE") != std::string::npos || line.find("Uncaught") != std::string::npos) {
      r.console.push_back(line);
    }
  }
  return r;
}

/// A screenshot of `page` at `width` x `height` CSS pixels into `png`; true when it was written.
bool screenshot(const std::string& chromium, const fs::path& page, const fs::path& scratch, const fs::path& png,
                int width, int height, const std::string& fragment = "") {
  fs::remove(png);
  const std::string command = chromiumCommand(chromium, scratch) + " --virtual-time-budget=3000 --screenshot=" +
                              test::shellQuote(png.string()) + " --window-size=" + std::to_string(width) + "," +
                              std::to_string(height) + " " +
                              test::shellQuote("file://" + fs::absolute(page).string() + fragment) + " >/dev/null 2>&1";
  shell(command);
  return fs::exists(png) && fs::file_size(png) > 1000;
}

/// The ids report.html's figures carry (docs/outputs.md), for a dataset of `captures` captures.
std::vector<std::string> expectedFigures(int captures) {
  std::vector<std::string> ids = {"verdict", "summary", "checks-axes", "marker-rms", "contacts",
                                  "robot-xy", "robot-xz", "gantry-axes", "config"};
  for (int k = 0; k < captures; ++k) {
    ids.push_back("cap" + std::to_string(k) + "-image");
    ids.push_back("cap" + std::to_string(k) + "-residuals");
  }
  return ids;
}

/// The ids of `ids` that the rendered DOM lacks (Chromium writes attributes with double quotes).
std::vector<std::string> missingIds(const std::string& dom, const std::vector<std::string>& ids) {
  std::vector<std::string> missing;
  for (const auto& id : ids) {
    if (dom.find("id=\"" + id + "\"") == std::string::npos) missing.push_back(id);
  }
  return missing;
}

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& i : items) out += (out.empty() ? "" : "\n") + i;
  return out;
}

/// samples/demo calibrated into `out` with `extra` options; the exit code must be 0.
void calibrateDemo(const fs::path& out, const std::string& extra = "") {
  const auto r = test::runCli("calibrate " + test::shellQuote((test::sourceDir() / "samples" / "demo").string()) +
                              " --out " + test::shellQuote(out.string()) + extra);
  INFO(r.output);
  REQUIRE(r.code == 0);
  REQUIRE(fs::exists(out / "report.html"));
}

}  // namespace

TEST_CASE("browser: the check itself sees a console error and a missing figure", "[browser][errors]") {
  GANTRYCAL_REQUIRE_CHROMIUM(chromium);
  const auto dir = test::scratchDir("browser_selfcheck");
  // A page that logs an error, throws, and tries the network: all three must be seen.
  pipeline::writeFileAtomically(dir / "bad.html",
                                "<!DOCTYPE html><html><body><figure id='verdict'></figure>"
                                "<img src='http://example.invalid/x.png'>"
                                "<script>console.error('deliberate'); undefinedFunction();</script></body></html>");
  const Render r = renderDom(*chromium, dir / "bad.html", dir);
  INFO(r.log);
  CHECK(r.code == 0);
  CHECK(r.console.size() >= 2);
  CHECK_THAT(joined(r.console), Contains("deliberate") && Contains("Uncaught"));
  CHECK(missingIds(r.dom, {"verdict"}).empty());
  CHECK(missingIds(r.dom, {"verdict", "robot-xy"}) == std::vector<std::string>{"robot-xy"});
}

TEST_CASE("browser: report.html of samples/demo renders without a console message and with every figure",
          "[browser]") {
  GANTRYCAL_REQUIRE_CHROMIUM(chromium);
  const auto dir = test::scratchDir("browser_demo");
  calibrateDemo(dir / "out");
  const fs::path page = dir / "out" / "report.html";
  const auto report = nlohmann::json::parse(pipeline::readFile(dir / "out" / "report.json"));
  const int captures = static_cast<int>(report["captures"].size());
  REQUIRE(captures == 3);

  const Render r = renderDom(*chromium, page, dir);
  INFO("chromium log:\n" << r.log);
  REQUIRE(r.code == 0);
  REQUIRE_FALSE(r.dom.empty());
  CHECK(joined(r.console).empty());
  CHECK(joined(missingIds(r.dom, expectedFigures(captures))).empty());
  CHECK_THAT(r.dom, Contains("class=\"big\">PASS</p>"));
  CHECK(report["verdict"]["state"] == "pass");

  // Screenshots for a person (kept in the build tree): desktop, phone width, a picture enlarged.
  CHECK(screenshot(*chromium, page, dir, dir / "desktop.png", 1200, 4000));
  CHECK(screenshot(*chromium, page, dir, dir / "phone.png", 390, 3000));
  CHECK(screenshot(*chromium, page, dir, dir / "enlarged.png", 1100, 900, "#cap0-image"));
  // Printed to PDF (A4 from the page's @page rule).
  const fs::path pdf = dir / "report.pdf";
  shell(chromiumCommand(*chromium, dir) + " --no-pdf-header-footer --print-to-pdf=" + test::shellQuote(pdf.string()) +
        " " + test::shellQuote("file://" + fs::absolute(page).string()) + " >/dev/null 2>&1");
  REQUIRE(fs::exists(pdf));
  CHECK(pipeline::readFile(pdf).rfind("%PDF", 0) == 0);
}

TEST_CASE("browser: a FAIL verdict renders at the top with its reason", "[browser]") {
  GANTRYCAL_REQUIRE_CHROMIUM(chromium);
  const auto dir = test::scratchDir("browser_fail");
  calibrateDemo(dir / "out", " --tolerance 0.001");
  const auto report = nlohmann::json::parse(pipeline::readFile(dir / "out" / "report.json"));
  CHECK(report["verdict"]["state"] == "fail");
  CHECK(report["verdict"]["tolerance_mm"] == Approx(0.001));
  const Render r = renderDom(*chromium, dir / "out" / "report.html", dir);
  INFO("chromium log:\n" << r.log);
  REQUIRE(r.code == 0);
  CHECK(joined(r.console).empty());
  CHECK_THAT(r.dom, Contains("class=\"big\">FAIL</p>") && Contains("outside the tolerance of 0.0010 mm"));
  CHECK(r.dom.find("id=\"verdict\"") < r.dom.find("id=\"summary\""));
  CHECK(screenshot(*chromium, dir / "out" / "report.html", dir, dir / "fail.png", 1200, 900));
}

TEST_CASE("browser: a refused run's page shows the refusal on top and the captures, no result", "[browser]") {
  GANTRYCAL_REQUIRE_CHROMIUM(chromium);
  const auto dir = test::scratchDir("browser_refused");
  // The demo with one robot value typed 3300 for 330: refused, capture 'x' named.
  const fs::path demo = test::sourceDir() / "samples" / "demo";
  std::string yaml = pipeline::readFile(demo / "dataset.yaml");
  const auto replace = [&](const std::string& from, const std::string& to) {
    for (std::size_t at = yaml.find(from); at != std::string::npos; at = yaml.find(from, at + to.size())) {
      yaml.replace(at, from.size(), to);
    }
  };
  replace("cloud: captures/", "cloud: " + (demo / "captures").string() + "/");
  replace("robot: [330, 370, 347]", "robot: [3300, 370, 347]");
  REQUIRE(yaml.find("[3300, 370, 347]") != std::string::npos);
  pipeline::writeFileAtomically(dir / "dataset.yaml", yaml);
  const auto run = test::runCli("calibrate " + test::shellQuote((dir / "dataset.yaml").string()) + " --out " +
                                test::shellQuote((dir / "out").string()));
  INFO(run.output);
  REQUIRE(run.code == 1);
  REQUIRE(fs::exists(dir / "out" / "report.html"));
  CHECK_FALSE(fs::exists(dir / "out" / "calibration.yaml"));
  const Render r = renderDom(*chromium, dir / "out" / "report.html", dir);
  INFO("chromium log:\n" << r.log);
  REQUIRE(r.code == 0);
  CHECK(joined(r.console).empty());
  CHECK_THAT(r.dom, Contains("class=\"big\">REFUSED</p>") && Contains("<code>inconsistent_moves</code>") &&
                        Contains("the robot position of capture 'x' is off by about"));
  CHECK(r.dom.find("id=\"refusal\"") < r.dom.find("id=\"captures\""));
  // The capture the refusal names is marked and linked from the banner.
  CHECK_THAT(r.dom, Contains("Named by the refusal, marked below: <a href=\"#cap1\">capture x</a>") &&
                        Contains("class=\"card fail named\"") && Contains("named by the refusal</span>"));
  CHECK(joined(missingIds(r.dom, {"cap0-image", "cap1-image", "cap2-image", "moves", "config"})).empty());
  CHECK(r.dom.find("tool_T_sensor (p_tool") == std::string::npos);
  CHECK(r.dom.find("id=\"verdict\"") == std::string::npos);
  CHECK(screenshot(*chromium, dir / "out" / "report.html", dir, dir / "refused.png", 1200, 900));
}
