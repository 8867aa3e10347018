// The capture assistant (`gantrycal assist`, pipeline/assist.h, docs/assist.md; issue 28): its input
// lines, the folder it watches, the session's judgement of each capture and touch, and the whole
// session end to end through the real binary -- the simulator's captures written into the folder
// one by one (the first one half-written at first), the robot positions appended to a file or typed
// at the prompt, a mistake made and corrected, the touches checked, dataset.yaml written and
// calibrated, and the log replayed.
#include "cli_runner.h"
#include "test_support.h"

#include <gantrycal/pipeline/assist.h>
#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/pipeline/simulator.h>

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <csignal>

#include <sys/stat.h>
#include <sys/wait.h>

namespace fs = std::filesystem;
using namespace gantrycal;
using namespace gantrycal::pipeline;
using Catch::Matchers::Contains;

namespace {

/// The demo preset as a small 400 x 320 px cell without clutter.
SimulatorOptions smallCell(std::uint64_t seed) {
  SimulatorOptions o = simulatorPreset("demo");
  o.seed = seed;
  o.width_px = 400;
  o.height_px = 320;
  o.clutter_count = 0;
  o.check_count = 6;
  // Checks whose mirrored and swapped indices are other markers of the board (7 x 9).
  o.check_markers = {{1, 2, -1}, {5, 3, -1}, {2, 6, -1}, {4, 7, -1}, {3, 1, -1}, {6, 5, -1}};
  return o;
}

/// The setup a user writes for the session: the simulated dataset's board and sensor.
fs::path writeSetup(const Dataset& ds, const fs::path& file, bool fixed = false) {
  writeFileAtomically(file, fmt::format("format: gantrycal-dataset/1\n{}sensor:\n  cloud_units: mm\nboard:\n"
                                        "  pattern: {}\n  rows: {}\n  cols: {}\n  spacing: {}\n",
                                        fixed ? "mounting: eye_to_hand\n" : "", toString(ds.board.pattern),
                                        ds.board.rows, ds.board.cols, ds.board.spacing_mm));
  return file;
}

std::string readText(const fs::path& file) {
  std::ifstream in(file);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Waits (up to 60 s) until `file` holds `text`; false when it never does (the caller stops the
/// assistant, joins its thread, then fails: a Catch2 failure must not unwind past a running thread).
bool waitFor(const fs::path& file, const std::string& text) {
  const auto start = std::chrono::steady_clock::now();
  while (readText(file).find(text) == std::string::npos) {
    if (std::chrono::steady_clock::now() - start > std::chrono::seconds(60)) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

void append(const fs::path& file, const std::string& line) {
  std::ofstream out(file, std::ios::app);
  out << line << "\n";
}

std::string position(const Eigen::Vector3d& v) { return fmt::format("{:.9g} {:.9g} {:.9g}", v.x(), v.y(), v.z()); }

std::string touchLine(const char* kind, const MarkerRef& m, const Eigen::Vector3d& v) {
  return fmt::format("{} {} {} {}", kind, m.row, m.col, position(v));
}

/// The capture stages' view of a simulated dataset, for sessions driven in-process.
struct Cell {
  fs::path dir;
  Dataset ds;
};

Cell simulatedCell(const std::string& name, SimulatorOptions o) {
  Cell c;
  c.dir = test::scratchDir(name);
  c.ds = simulateDataset(o, c.dir / "sim").dataset;
  return c;
}

}  // namespace

TEST_CASE("assist input: every line form, and what a wrong one says", "[assist]") {
  const Board board = Board::chessboard(7, 9, 15.0);
  using K = AssistInput::Kind;
  CHECK(parseAssistInput("  # a comment", board).kind == K::empty);
  AssistInput a = parseAssistInput("270, 370.5, -3", board);
  CHECK(a.kind == K::robot);
  CHECK(a.mm.isApprox(Eigen::Vector3d(270, 370.5, -3)));
  CHECK(parseAssistInput("robot [1 2 3]", board).kind == K::robot);
  a = parseAssistInput("robot cap_7 1 2 3", board);
  CHECK(a.kind == K::robot_for);
  CHECK(a.capture == "cap_7");
  a = parseAssistInput("contact 6 0 262.2 324.7 3.0", board);
  CHECK(a.kind == K::contact);
  CHECK(a.marker == MarkerRef{6, 0, -1});
  CHECK(parseAssistInput("check 0 8 1 2 3", board).kind == K::check);
  CHECK(parseAssistInput("drop x", board).kind == K::drop);
  CHECK(parseAssistInput("skip", board).kind == K::skip);
  CHECK(parseAssistInput("touches", board).kind == K::touches);
  CHECK(parseAssistInput("done", board).kind == K::done);
  CHECK(parseAssistInput("quit", board).kind == K::quit);
  a = parseAssistInput("contact 7 0 1 2 3", board);
  CHECK(a.kind == K::invalid);
  CHECK_THAT(a.error, Contains("marker [7, 0] is not on the board"));
  a = parseAssistInput("270 370", board);
  CHECK(a.kind == K::invalid);
  CHECK_THAT(a.error, Contains("three numbers"));
  a = parseAssistInput("270 370 nan", board);
  CHECK(a.kind == K::invalid);
  CHECK_THAT(parseAssistInput("go", board).error, Contains("'contact ROW COL X Y Z'"));
  const Board charuco = Board::charuco(5, 7, 20.0, 15.0, "DICT_4X4_50");
  a = parseAssistInput("contact 12 1 2 3", charuco);
  CHECK(a.kind == K::contact);
  CHECK(a.marker.id == 12);
  CHECK_THAT(parseAssistInput("contact 1 2 1 2 3", charuco).error, Contains("'contact ID X Y Z'"));
}

TEST_CASE("assist folder: a capture is offered once its files stop changing, never while written", "[assist]") {
  const fs::path dir = test::scratchDir("assist_watcher");
  CaptureFolderWatcher watcher(dir, false, 0);
  CHECK(watcher.poll().empty());
  writeFileAtomically(dir / "a.pcd", "part");
  CHECK(watcher.poll().empty());  // first seen
  append(dir / "a.pcd", "more");  // still growing
  CHECK(watcher.poll().empty());
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  auto ready = watcher.poll();  // unchanged over two looks
  REQUIRE(ready.size() == 1);
  CHECK(ready[0].id == "a");
  CHECK(ready[0].cloud == dir / "a.pcd");
  CHECK_FALSE(ready[0].image);
  CHECK(watcher.poll().empty());  // offered once
  // Unreadable: offered again only once it changes.
  watcher.retry("a");
  CHECK(watcher.poll().empty());
  append(dir / "a.pcd", "rest");
  CHECK(watcher.poll().empty());
  CHECK(watcher.poll().size() == 1);
  // A cloud with its image of the same stem; other files are not captures.
  writeFileAtomically(dir / "b.ply", "x");
  writeFileAtomically(dir / "b.png", "x");
  writeFileAtomically(dir / "notes.txt", "x");
  writeFileAtomically(dir / "c.png", "x");  // an image without a cloud
  CHECK(watcher.poll().empty());
  ready = watcher.poll();
  REQUIRE(ready.size() == 1);
  CHECK(ready[0].id == "b");
  REQUIRE(ready[0].image);
  CHECK(*ready[0].image == dir / "b.png");
  // Depth maps: NAME_depth + NAME_image, or NAME.depth + NAME.
  const fs::path depth_dir = test::scratchDir("assist_watcher_depth");
  CaptureFolderWatcher depth(depth_dir, true, 0);
  writeFileAtomically(depth_dir / "s1_depth.png", "x");
  CHECK(depth.poll().empty());
  CHECK(depth.poll().empty());  // no image yet
  writeFileAtomically(depth_dir / "s1_image.png", "x");
  CHECK(depth.poll().empty());
  ready = depth.poll();
  REQUIRE(ready.size() == 1);
  CHECK(ready[0].id == "s1");
  REQUIRE(ready[0].depth);
  CHECK(*ready[0].depth == depth_dir / "s1_depth.png");
  writeFileAtomically(depth_dir / "s2.depth.tiff", "x");
  writeFileAtomically(depth_dir / "s2.png", "x");
  CHECK(depth.poll().empty());
  ready = depth.poll();
  REQUIRE(ready.size() == 1);
  CHECK(ready[0].id == "s2");
  REQUIRE(ready[0].image);
  CHECK(*ready[0].image == depth_dir / "s2.png");
  // The settling time: a file written just now waits.
  CaptureFolderWatcher slow(dir, false, 60000);
  writeFileAtomically(dir / "d.pcd", "x");
  CHECK(slow.poll().empty());
  CHECK(slow.poll().empty());
}

TEST_CASE("assist session: robot positions that disagree with the sensor are named at once, with the capture",
          "[assist]") {
  SimulatorOptions o = smallCell(12);
  o.moves_mm = {{60, 0, 0}, {0, 60, 0}, {0, 0, 40}};
  const Cell cell = simulatedCell("assist_session_moves", o);
  const Dataset setup = loadSetup(writeSetup(cell.ds, cell.dir / "setup.yaml"));
  std::vector<std::string> said;
  auto run = [&](const std::vector<std::string>& positions) {
    said.clear();
    AssistSession session(setup, PipelineConfig{}, AssistOptions{}, [&](const std::string& l) { said.push_back(l); });
    for (std::size_t k = 0; k < positions.size(); ++k) {
      REQUIRE(session.addCapture(cell.ds.captures[k]));
      REQUIRE(session.waitingFor() == cell.ds.captures[k].id);
      const AssistInput in = parseAssistInput(positions[k], setup.board);
      REQUIRE(session.ready(in));
      session.apply(in);
    }
    std::string all;
    for (const auto& l : said) all += l + "\n";
    return all;
  };
  std::vector<std::string> good;
  for (const auto& c : cell.ds.captures) good.push_back(position(c.robot_mm));
  // As captured: no problem; the plan asks for a move across the first, then out of the plane.
  std::string out = run(good);
  INFO(out);
  CHECK_THAT(out, !Contains("problem"));
  CHECK_THAT(out, Contains("next: jog along X or Y by up to"));
  // The advice after the second and the third capture.
  std::vector<std::string> advice;
  for (const auto& l : said) {
    if (l.rfind("next: jog ", 0) == 0 && l.rfind("next: jog along", 0) != 0) advice.push_back(l);
  }
  REQUIRE(advice.size() >= 2);
  CHECK_THAT(advice[0], Contains("next: jog +Y") || Contains("next: jog -Y") || Contains("next: jog by"));
  CHECK_THAT(advice[1], Contains("next: jog +Z") || Contains("next: jog -Z"));
  CHECK_THAT(advice[1], Contains("the moves so far lie in one plane"));
  // In metres.
  std::vector<std::string> metres;
  for (const auto& c : cell.ds.captures) metres.push_back(position(c.robot_mm / 1000.0));
  out = run({metres[0], metres[1]});
  CHECK_THAT(out, Contains("problem: capture 'x': the robot's move reads 0.0600 mm where the sensor saw"));
  CHECK_THAT(out, Contains("the positions are in metres"));
  // A typo in the second capture's position.
  out = run({good[0], "330 37 347"});
  CHECK_THAT(out, Contains("problem: capture 'x': the robot moved 338.36 mm"));
  CHECK_THAT(out, Contains("`robot x X Y Z` corrects it"));
  // Two positions swapped among four: the move check names them.
  out = run({good[0], good[2], good[1], good[3]});
  CHECK_THAT(out, Contains("problem: "));
  CHECK_THAT(out, Contains("swapped"));
}

TEST_CASE("assist session: the advice stays within the travel, counts the contacts, and says when only more contacts "
          "reach the target",
          "[assist]") {
  // --travel as typed, and what a wrong one says.
  std::string why;
  const auto travel = parseTravel("0:335,370:800,-100:390", &why);
  REQUIRE(travel);
  CHECK(travel->min_mm.isApprox(Eigen::Vector3d(0, 370, -100)));
  CHECK(travel->max_mm.isApprox(Eigen::Vector3d(335, 800, 390)));
  CHECK(toString(*travel) == "0:335,370:800,-100:390");
  CHECK(travel->contains(Eigen::Vector3d(335, 370, 0)));
  CHECK_FALSE(travel->contains(Eigen::Vector3d(336, 400, 0)));
  CHECK_FALSE(parseTravel("0:335,370:800", &why));
  CHECK_THAT(why, Contains("three ranges are needed"));
  CHECK_FALSE(parseTravel("0:335,800:370,0:1", &why));
  CHECK_THAT(why, Contains("Y's minimum is not below its maximum"));
  CHECK_FALSE(parseTravel("0:335,370:8x0,0:1", &why));
  CHECK_THAT(why, Contains("Y's maximum '8x0' is not a number"));
  CHECK_FALSE(parseTravel("0:335,370:800,0:1,4:5", &why));
  CHECK_THAT(why, Contains("more than three ranges"));
  CHECK_FALSE(parseTravel("0-335,370:800,0:1", &why));
  CHECK_THAT(why, Contains("X's range '0-335' has no ':'"));

  SimulatorOptions o = smallCell(12);
  o.moves_mm = {{60, 0, 0}, {0, 60, 0}, {0, 0, 40}};
  const Cell cell = simulatedCell("assist_session_travel", o);
  const Dataset setup = loadSetup(writeSetup(cell.ds, cell.dir / "setup.yaml"));
  auto run = [&](const AssistOptions& options) {
    std::vector<std::string> said;
    AssistSession session(setup, PipelineConfig{}, options, [&](const std::string& l) { said.push_back(l); });
    for (const auto& c : cell.ds.captures) {
      REQUIRE(session.addCapture(c));
      session.apply(parseAssistInput(position(c.robot_mm), setup.board));
    }
    return said;
  };
  // The travel: every move advised ends within it (the moves made stand at its edges).
  AssistOptions limited;
  limited.travel = travel;
  int advised = 0;
  for (const auto& l : run(limited)) {
    const std::size_t at = l.find("(to robot [");
    if (l.rfind("next: jog ", 0) != 0 || at == std::string::npos) continue;
    INFO(l);
    std::istringstream in(l.substr(at + 11));
    Eigen::Vector3d robot;
    char comma = 0;
    in >> robot.x() >> comma >> robot.y() >> comma >> robot.z();
    REQUIRE(in);
    CHECK(travel->contains(robot));
    CHECK_THAT(l, Contains("(with 2 contacts)"));
    ++advised;
  }
  CHECK(advised >= 2);
  // Contacts: the prediction counts those advised; a target the touches' own noise cannot reach
  // (sqrt(3 / 2) x 0.03 = 0.037 mm with 2) asks for more of them, not more captures.
  AssistOptions strict;
  strict.target_mm = 0.03;
  std::string all;
  for (const auto& l : run(strict)) all += l + "\n";
  INFO(all);
  CHECK_THAT(all, Contains("the touches alone leave 0.037 mm with 2 contacts (0.030 mm each), at or above the target "
                           "0.030 mm however many captures: advise 4 or more (`--contacts 4`) or a higher target"));
  // A target no number of contacts reaches.
  AssistOptions impossible;
  impossible.target_mm = 0.005;
  all.clear();
  for (const auto& l : run(impossible)) all += l + "\n";
  CHECK_THAT(all, Contains("however many captures: even 20 contacts leave 0.012 mm; set a target above that"));
  AssistOptions four;
  four.contacts_wanted = 4;
  four.target_mm = 0.03;
  all.clear();
  for (const auto& l : run(four)) all += l + "\n";
  CHECK_THAT(all, Contains("(with 4 contacts)"));
  CHECK_THAT(all, !Contains("the touches alone leave"));
}

TEST_CASE("assist session: a capture without the board is left out, its position still taken, and drop and skip "
          "keep the pairing",
          "[assist]") {
  const Cell cell = simulatedCell("assist_session_left_out", smallCell(12));
  // The setup names a board of another size: the captures show no such board.
  Dataset wrong = cell.ds;
  wrong.board.rows = 5;
  const Dataset bad_setup = loadSetup(writeSetup(wrong, cell.dir / "wrong.yaml"));
  std::vector<std::string> said;
  AssistSession bad(bad_setup, PipelineConfig{}, AssistOptions{}, [&](const std::string& l) { said.push_back(l); });
  std::string error;
  REQUIRE(bad.addCapture(cell.ds.captures[0], &error));  // said, not retried
  CHECK(error.empty());
  CHECK(bad.waitingFor() == std::string("origin"));
  bad.apply(parseAssistInput(position(cell.ds.captures[0].robot_mm), bad_setup.board));
  REQUIRE_FALSE(said.empty());
  CHECK_THAT(said.back(), Contains("capture 'origin' left out; robot [270, 370, 347]: "));
  CHECK_FALSE(bad.waitingFor());
  CHECK(bad.dataset().captures.empty());
  // An unreadable capture is not taken (the caller offers it again once it changes).
  CaptureSpec missing = cell.ds.captures[1];
  missing.cloud = cell.dir / "no_such.pcd";
  missing.id = "missing";
  CHECK_FALSE(bad.addCapture(missing, &error));
  CHECK_THAT(error, Contains("no_such.pcd"));
  CHECK_FALSE(bad.waitingFor());

  const Dataset setup = loadSetup(writeSetup(cell.ds, cell.dir / "setup.yaml"));
  said.clear();
  AssistSession session(setup, PipelineConfig{}, AssistOptions{}, [&](const std::string& l) { said.push_back(l); });
  auto apply = [&](const std::string& line) {  // everything said for it
    const AssistInput in = parseAssistInput(line, setup.board);
    if (!session.ready(in)) return "waits for " + session.waitsFor(in);
    const std::size_t from = said.size();
    session.apply(in);
    std::string all;
    for (std::size_t i = from; i < said.size(); ++i) all += said[i] + "\n";
    return all;
  };
  REQUIRE(session.addCapture(cell.ds.captures[0]));
  CHECK_THAT(apply("done"), Contains("waits for the robot position of capture 'origin'"));
  apply(position(cell.ds.captures[0].robot_mm));
  REQUIRE(session.addCapture(cell.ds.captures[1]));
  CHECK_THAT(apply("drop x"), Contains("capture 'x': dropped"));  // dropped while it waited
  CHECK_FALSE(session.waitingFor());
  CHECK_THAT(apply("done"), Contains("waits for 3 usable captures"));
  REQUIRE(session.addCapture(cell.ds.captures[2]));
  CHECK_THAT(apply("skip"), Contains("capture 'y': skipped"));
  CHECK_THAT(apply("robot y " + position(cell.ds.captures[2].robot_mm)), Contains("capture 'y': board found"));
  CHECK(session.dataset().captures.size() == 2);
  CHECK_THAT(apply("robot nope 1 2 3"), Contains("no capture 'nope'"));
}

TEST_CASE("assist setup: dataset.yaml's keys without captures and touches", "[assist]") {
  const fs::path dir = test::scratchDir("assist_setup");
  writeFileAtomically(dir / "setup.yaml", "format: gantrycal-dataset/1\nrobot_axes: [x, y, -z]\nboard:\n"
                                          "  pattern: circles\n  rows: 4\n  cols: 5\n  spacing: 20\n");
  const Dataset ds = loadSetup(dir / "setup.yaml");
  CHECK(ds.board.pattern == Pattern::circles);
  CHECK(ds.robot_axes.toBase(Eigen::Vector3d(1, 2, 3)).isApprox(Eigen::Vector3d(1, 2, -3)));
  writeFileAtomically(dir / "with_captures.yaml",
                      "format: gantrycal-dataset/1\nboard:\n  pattern: circles\n  rows: 4\n  cols: 5\n"
                      "  spacing: 20\ncaptures: []\n");
  CHECK_THROWS_WITH(loadSetup(dir / "with_captures.yaml"), Contains("a setup has no captures or touches"));
  // A C axis: said at its line, with how to make the session anyway.
  writeFileAtomically(dir / "with_c.yaml", "format: gantrycal-dataset/1\nboard:\n  pattern: circles\n  rows: 4\n"
                                           "  cols: 5\n  spacing: 20\nc_axis: {sensor: before_c}\n");
  CHECK_THROWS_WITH(loadSetup(dir / "with_c.yaml"),
                    Contains((dir / "with_c.yaml").string() + ":7: 'c_axis': the assistant does not take a C axis yet") &&
                        Contains("make the session at C = 0") && Contains("run `gantrycal calibrate`"));
  writeFileAtomically(dir / "unknown.yaml", "format: gantrycal-dataset/1\nbord: {}\n");
  CHECK_THROWS_AS(loadSetup(dir / "unknown.yaml"), DatasetError);
}

TEST_CASE("assist session: the touches advised are far apart and each touch is checked against the captures",
          "[assist]") {
  const Cell cell = simulatedCell("assist_session_touches", smallCell(12));
  const Dataset setup = loadSetup(writeSetup(cell.ds, cell.dir / "setup.yaml"));
  std::vector<std::string> said;
  AssistOptions options;
  options.picture_dir = cell.dir / "pictures";
  AssistSession session(setup, PipelineConfig{}, options, [&](const std::string& l) { said.push_back(l); });
  auto apply = [&](const std::string& line) {
    const AssistInput in = parseAssistInput(line, setup.board);
    REQUIRE(session.ready(in));
    session.apply(in);
    return said.back();
  };
  for (const auto& c : cell.ds.captures) {
    REQUIRE(session.addCapture(c));
    apply(position(c.robot_mm));
  }
  CHECK_THAT(apply("done"), Contains("touches: touch these markers of capture 'origin'"));
  // The contacts: two opposite corners of the board (either diagonal).
  CHECK_THAT(said.back(), Contains("as contacts [0, 0], [6, 8]") || Contains("as contacts [6, 8], [0, 0]") ||
                              Contains("as contacts [0, 8], [6, 0]") || Contains("as contacts [6, 0], [0, 8]"));
  CHECK(fs::exists(options.picture_dir / "reference.png"));
  const TouchEntry& c0 = cell.ds.contacts[0];
  CHECK_THAT(apply(touchLine("contact", c0.marker, c0.base_mm / 1000.0)), Contains("reads like metres"));
  CHECK_THAT(apply(touchLine("contact", c0.marker, c0.base_mm)), Contains("taken (the first touch"));
  const TouchEntry& k0 = cell.ds.checks[0];
  REQUIRE(k0.marker == MarkerRef{1, 2, -1});
  // The same touch typed with the columns counted from the other side, then with rows and columns swapped.
  CHECK_THAT(apply(touchLine("check", {1, 6, -1}, k0.base_mm)),
             Contains("is where the captures put marker [1, 2], not [1, 6]: the columns numbered from the other side"));
  CHECK_THAT(apply(touchLine("check", {2, 1, -1}, k0.base_mm)), Contains("rows and columns swapped"));
  CHECK_THAT(apply(touchLine("check", {5, 2, -1}, k0.base_mm)), Contains("the rows numbered from the other side"));
  CHECK_THAT(apply(touchLine("check", k0.marker, k0.base_mm + Eigen::Vector3d(0, 0, 6))),
             Contains("mm from where the captures put that marker (more than 3.8 mm)"));
  CHECK_THAT(apply(touchLine("check", k0.marker, k0.base_mm)), Contains("agrees with the captures"));
  CHECK_THAT(apply(touchLine("check", k0.marker, k0.base_mm / 25.4)), Contains("touched already"));
  // Taken back, then typed in inches.
  CHECK_THAT(apply("untouch 1 2"), Contains("check [1, 2]: taken back"));
  CHECK_THAT(apply(touchLine("check", k0.marker, k0.base_mm / 25.4)), Contains("reads like inches"));
  CHECK_THAT(apply(touchLine("check", k0.marker, k0.base_mm)), Contains("agrees with the captures"));
  CHECK_THAT(apply("untouch 3 3"), Contains("has no touch to take back"));
  CHECK(session.phase() == AssistSession::Phase::touches);
  apply("done");
  CHECK(session.phase() == AssistSession::Phase::finished);
  const Dataset ds = session.dataset();
  REQUIRE(ds.captures.size() == 3);
  CHECK(ds.contacts.size() == 1);
  CHECK(ds.checks.size() == 1);
  CHECK(ds.checks[0].marker == k0.marker);
}

TEST_CASE("assist end to end: captures written one by one, positions appended to a file, a typo corrected, "
          "then replayed",
          "[assist][cli]") {
  SimulatorOptions o = smallCell(12);
  o.moves_mm = {{60, 0, 0}, {0, 60, 0}, {0, 0, 40}};
  const Cell cell = simulatedCell("assist_e2e_file", o);
  const fs::path setup = writeSetup(cell.ds, cell.dir / "setup.yaml");
  const fs::path watch = cell.dir / "captures";
  const fs::path input = cell.dir / "robot.txt";
  fs::create_directories(watch);
  writeFileAtomically(input, "");
  test::CliResult result;
  std::thread assistant([&] {
    result = test::runCliUnchecked(fmt::format("assist {} --setup {} --input {} --timeout 60 --poll-ms 50 "
                                               "--contacts 2 --travel=-1000:1000,-1000:1000,-1000:1000",
                                               test::shellQuote(watch.string()), test::shellQuote(setup.string()),
                                               test::shellQuote(input.string())));
  });
  const fs::path said = watch / "assist.txt";
  auto copy = [&](std::size_t k) {
    const fs::path& from = cell.ds.captures[k].cloud;
    fs::copy_file(from, watch / from.filename(), fs::copy_options::overwrite_existing);
  };
  // The first capture half-written, then completed: the assistant reads it only complete.
  {
    const std::string whole = readText(cell.ds.captures[0].cloud);
    std::ofstream part(watch / cell.ds.captures[0].cloud.filename(), std::ios::binary);
    part << whole.substr(0, whole.size() / 2) << std::flush;
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    part << whole.substr(whole.size() / 2) << std::flush;
  }
  std::string missed;  // what the assistant never said
  auto expect = [&](const std::string& text) {
    if (missed.empty() && !waitFor(said, text)) missed = text;
    return missed.empty();
  };
  append(input, position(cell.ds.captures[0].robot_mm));
  if (expect("capture '00_origin': board found, 63/63 markers")) {
    copy(1);
    append(input, "330 37 347");  // a typo
  }
  if (expect("problem: capture '01_x'")) append(input, "robot 01_x " + position(cell.ds.captures[1].robot_mm));
  if (expect("capture '01_x': robot position now")) {
    copy(2);
    append(input, position(cell.ds.captures[2].robot_mm));
  }
  if (expect("capture '02_y': board found")) {
    copy(3);
    append(input, position(cell.ds.captures[3].robot_mm));
    append(input, "done");
  }
  if (expect("touches: touch these markers")) {
    for (const auto& c : cell.ds.contacts) append(input, touchLine("contact", c.marker, c.base_mm));
    for (const auto& c : cell.ds.checks) append(input, touchLine("check", c.marker, c.base_mm));
    append(input, "done");
  } else {
    append(input, "quit");
  }
  assistant.join();
  INFO("assist.txt:\n" << readText(said));
  REQUIRE(missed.empty());
  INFO(result.output);
  CHECK(result.code == 0);
  CHECK_THAT(result.output, !Contains("cannot be read"));  // the half-written file was never parsed
  CHECK_THAT(result.output, Contains("capture '03_z': board found"));
  CHECK_THAT(result.output, Contains("verdict: PASS"));
  CHECK_THAT(result.output, Contains("calibration: exit 0: calibrated"));
  CHECK(fs::exists(watch / "result" / "calibration.yaml"));
  CHECK(fs::exists(watch / "assist" / "reference.png"));
  // dataset.yaml in the documented format, with the corrected position.
  const Dataset written = loadDataset(watch / "dataset.yaml");
  REQUIRE(written.captures.size() == 4);
  for (std::size_t k = 0; k < 4; ++k) {
    CHECK(written.captures[k].robot_mm.isApprox(cell.ds.captures[k].robot_mm, 1e-9));
    CHECK(written.captures[k].cloud.filename() == cell.ds.captures[k].cloud.filename());
  }
  CHECK(written.contacts.size() == cell.ds.contacts.size());
  CHECK(written.checks.size() == cell.ds.checks.size());
  // The log keeps the options a replay needs.
  CHECK_THAT(readText(watch / "assist.log"), Contains("\ncontacts\t2\ntravel\t-1000:1000,-1000:1000,-1000:1000\n"));
  // The log replays the session: the same lines, the same dataset.
  const test::CliResult replay = test::runCli("assist " + test::shellQuote(watch.string()) + " --replay");
  INFO(replay.output);
  CHECK(replay.code == 0);
  CHECK_THAT(replay.output, Contains("replay: the same "));
  CHECK(loadDataset(watch / "replay" / "dataset.yaml").captures.size() == 4);
  // A session already in the folder is not overwritten.
  const test::CliResult again = test::runCli(fmt::format("assist {} --setup {}", test::shellQuote(watch.string()),
                                                         test::shellQuote(setup.string())));
  CHECK(again.code == 2);
  CHECK_THAT(again.output, Contains("holds a session already"));
  // A replay that does not say what the session said names the line.
  append(said, "a line the session never said");
  const test::CliResult differs = test::runCli("assist " + test::shellQuote(watch.string()) + " --replay");
  CHECK(differs.code == 1);
  CHECK_THAT(differs.output, Contains("differs from the session's"));
  // A capture file that is not the one the session read cannot be replayed.
  append(watch / cell.ds.captures[2].cloud.filename(), "# more");
  const test::CliResult changed = test::runCli("assist " + test::shellQuote(watch.string()) + " --replay");
  CHECK(changed.code == 2);
  CHECK_THAT(changed.output, Contains("capture '02_y' is not the file the session read"));
  // --replay takes nothing else.
  CHECK(test::runCli("assist " + test::shellQuote(watch.string()) + " --replay --setup x.yaml").code == 2);
}

TEST_CASE("assist end to end: the robot positions typed at the prompt", "[assist][cli]") {
  std::signal(SIGPIPE, SIG_IGN);  // an assistant that ended early must fail the test, not kill it
  const Cell cell = simulatedCell("assist_e2e_prompt", smallCell(14));
  const fs::path setup = writeSetup(cell.ds, cell.dir / "setup.yaml");
  const fs::path watch = cell.dir / "captures";
  fs::create_directories(watch);
  for (const auto& c : cell.ds.captures) fs::copy_file(c.cloud, watch / c.cloud.filename());
  const fs::path fifo = cell.dir / "keyboard";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  const fs::path out = cell.dir / "out.txt";
  int status = -1;
  std::thread assistant([&] {
    status = std::system(fmt::format("{}/apps/gantrycal assist {} --setup {} --timeout 60 --poll-ms 50 < {} > {} 2>&1",
                                     GANTRYCAL_BINARY_DIR, test::shellQuote(watch.string()),
                                     test::shellQuote(setup.string()), test::shellQuote(fifo.string()),
                                     test::shellQuote(out.string()))
                             .c_str());
  });
  std::string missed;
  {
    std::ofstream keyboard(fifo);  // opens once the assistant reads it
    auto expect = [&](const std::string& text) {
      if (missed.empty() && !waitFor(out, text)) missed = text;
      return missed.empty();
    };
    for (std::size_t k = 0; k < cell.ds.captures.size(); ++k) {
      const auto& c = cell.ds.captures[k];
      if (!expect("robot position of capture '" + fs::path(c.cloud).stem().string() + "'")) break;
      // `done` typed too early, before the last position: held, and applied once it came.
      if (k + 1 == cell.ds.captures.size()) {
        keyboard << "done" << std::endl;
        if (!expect("held: 'done' waits for the robot position of capture")) break;
      }
      keyboard << position(c.robot_mm) << std::endl;
    }
    if (expect("touches: touch these markers")) {
      keyboard << "contact 99 0 1 2 3" << std::endl;  // not on the board
    }
    if (expect("is not on the board")) {
      for (const auto& c : cell.ds.contacts) keyboard << touchLine("contact", c.marker, c.base_mm) << std::endl;
      for (const auto& c : cell.ds.checks) keyboard << touchLine("check", c.marker, c.base_mm) << std::endl;
    }
    keyboard << (missed.empty() ? "done" : "quit") << std::endl;
  }
  assistant.join();
  INFO(readText(out));
  REQUIRE(missed.empty());
  const std::string output = readText(out);
  INFO(output);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK_THAT(output, Contains("calibration: exit 0: calibrated"));
  CHECK(loadDataset(watch / "dataset.yaml").captures.size() == 3);
}

TEST_CASE("assist end to end: a fixed sensor, captures without moves, then the touches", "[assist][cli]") {
  SimulatorOptions o = smallCell(21);
  o.eye_to_hand = true;
  o.views = 2;
  o.contact_count = 4;
  const Cell cell = simulatedCell("assist_e2e_fixed", o);
  const fs::path setup = writeSetup(cell.ds, cell.dir / "setup.yaml", true);
  const fs::path watch = cell.dir / "captures";
  fs::create_directories(watch);
  for (const auto& c : cell.ds.captures) fs::copy_file(c.cloud, watch / c.cloud.filename());
  // Settled before the assistant looks: both are read in its first looks, before the touches begin.
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  std::string lines = "100 200 300\n";  // a robot position: a fixed sensor has none
  lines += "done\n";
  // The first two contacts' distance agrees; the third typed with a wrong column.
  const auto& cs = cell.ds.contacts;
  for (std::size_t i = 0; i < cs.size(); ++i) {
    MarkerRef m = cs[i].marker;
    if (i == 2) {
      lines += touchLine("contact", {m.row, m.col == 0 ? 1 : m.col - 1, -1}, cs[i].base_mm) + "\n";
    }
    lines += touchLine("contact", m, cs[i].base_mm) + "\n";
  }
  for (const auto& c : cell.ds.checks) lines += touchLine("check", c.marker, c.base_mm) + "\n";
  lines += "done\n";
  const fs::path input = cell.dir / "input.txt";
  writeFileAtomically(input, lines);
  const test::CliResult r = test::runCli(fmt::format("assist {} --setup {} --input {} --timeout 60 --poll-ms 50",
                                                     test::shellQuote(watch.string()), test::shellQuote(setup.string()),
                                                     test::shellQuote(input.string())));
  INFO(r.output);
  CHECK(r.code == 0);
  CHECK_THAT(r.output, Contains("mounting eye_to_hand has no robot positions"));
  CHECK_THAT(r.output, Contains("next: capture again"));
  CHECK_THAT(r.output, Contains("where the captures put them"));  // the wrong column, by its distances
  CHECK_THAT(r.output, Contains("calibration: exit 0: calibrated"));
  const Dataset written = loadDataset(watch / "dataset.yaml");
  CHECK(written.mounting == Mounting::eye_to_hand);
  CHECK(written.captures.size() == 2);
  CHECK(written.contacts.size() == cs.size());
}

TEST_CASE("assist end to end: depth maps with their images, the positions in the controller's axes", "[assist][cli]") {
  SimulatorOptions o = smallCell(16);
  o.capture_format = CaptureFileFormat::depth_png;
  const Cell cell = simulatedCell("assist_e2e_depth", o);
  REQUIRE(cell.ds.intrinsics);
  const auto& k = *cell.ds.intrinsics;
  // The controller counts Z downwards: the setup says so, and every position is typed as it shows it.
  const fs::path setup = cell.dir / "setup.yaml";
  writeFileAtomically(setup, fmt::format("format: gantrycal-dataset/1\nrobot_axes: [x, y, -z]\nsensor:\n"
                                         "  depth_units: {}\n  intrinsics: {{fx: {}, fy: {}, cx: {}, cy: {}}}\n"
                                         "board:\n  pattern: chessboard\n  rows: 7\n  cols: 9\n  spacing: 15\n",
                                         cell.ds.depth_units, k.fx, k.fy, k.cx, k.cy));
  const fs::path watch = cell.dir / "captures";
  fs::create_directories(watch);
  for (const auto& c : cell.ds.captures) {
    REQUIRE(c.depth);
    REQUIRE(c.image);
    fs::copy_file(*c.depth, watch / c.depth->filename());
    fs::copy_file(*c.image, watch / c.image->filename());
  }
  const Eigen::Vector3d flip(1, 1, -1);
  std::string lines;
  for (const auto& c : cell.ds.captures) lines += position(c.robot_mm.cwiseProduct(flip)) + "\n";
  lines += "done\n";
  for (const auto& c : cell.ds.contacts) lines += touchLine("contact", c.marker, c.base_mm.cwiseProduct(flip)) + "\n";
  for (const auto& c : cell.ds.checks) lines += touchLine("check", c.marker, c.base_mm.cwiseProduct(flip)) + "\n";
  lines += "done\n";
  const fs::path input = cell.dir / "input.txt";
  writeFileAtomically(input, lines);
  const test::CliResult r = test::runCli(fmt::format("assist {} --setup {} --input {} --timeout 60 --poll-ms 50",
                                                     test::shellQuote(watch.string()), test::shellQuote(setup.string()),
                                                     test::shellQuote(input.string())));
  INFO(r.output);
  CHECK(r.code == 0);
  CHECK_THAT(r.output, Contains("capture '00_origin': board found"));
  CHECK_THAT(r.output, !Contains("problem"));
  CHECK_THAT(r.output, Contains("calibration: exit 0: calibrated"));
  const Dataset written = loadDataset(watch / "dataset.yaml");
  REQUIRE(written.captures.size() == 3);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(written.captures[i].depth);
    CHECK(written.captures[i].robot_mm.isApprox(cell.ds.captures[i].robot_mm, 1e-9));  // in base again
  }
  // dataset.yaml keeps the controller's numbers, as typed.
  CHECK_THAT(readText(watch / "dataset.yaml"), Contains("robot_axes: [x, y, -z]"));
}
