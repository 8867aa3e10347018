// dataset.yaml: the strict parser and the writer (format gantrycal-dataset/1).
#include "test_support.h"

#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/pipeline/dataset.h>
#include <gantrycal/pipeline/file_io.h>

#include <sys/stat.h>

#include <algorithm>
#include <fstream>

namespace fs = std::filesystem;
using namespace gantrycal;
using namespace gantrycal::pipeline;
using Catch::Matchers::Contains;

namespace {

// The example of the spec (shared/spec/dataset-format.md), line for line.
const std::string kSpecExample = R"(format: gantrycal-dataset/1
units: mm
mounting: eye_in_hand
sensor:
  cloud_units: mm
board:
  pattern: chessboard
  rows: 7
  cols: 9
  spacing: 15.0
tool_rotation: [[1,0,0],[0,1,0],[0,0,1]]
captures:
  - id: origin
    cloud: captures/00_origin.pcd
    image: captures/00_origin.png
    robot: [270.0, 370.0, 347.0]
  - id: x
    cloud: captures/01_x.pcd
    robot: [330.0, 370.0, 347.0]
  - id: y
    cloud: captures/02_y.pcd
    robot: [270.0, 430.0, 347.0]
contacts:
  - marker: [6, 0]
    base: [358.73, 131.83, 4.01]
checks:
  - marker: [3, 4]
    base: [402.11, 171.90, 4.02]
)";

/// kSpecExample with `from` replaced by `to` (which must occur).
std::string edited(const std::string& from, const std::string& to) {
  std::string text = kSpecExample;
  const auto pos = text.find(from);
  REQUIRE(pos != std::string::npos);
  text.replace(pos, from.size(), to);
  return text;
}

std::string parseError(const std::string& text) {
  try {
    parseDataset(text, "/data/cell/dataset.yaml");
  } catch (const DatasetError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("the spec's example parses into the dataset model", "[dataset]") {
  const Dataset ds = parseDataset(kSpecExample, "/data/cell/dataset.yaml");
  CHECK(ds.cloud_units == filters::CloudUnits::mm);
  CHECK(ds.board.pattern == Pattern::chessboard);
  CHECK(ds.board.rows == 7);
  CHECK(ds.board.cols == 9);
  CHECK(ds.board.spacing_mm == 15.0);
  CHECK(ds.base_R_tool.isIdentity());
  REQUIRE(ds.captures.size() == 3);
  CHECK(ds.captures[0].id == "origin");
  CHECK(ds.captures[0].cloud == fs::path("/data/cell/captures/00_origin.pcd"));
  REQUIRE(ds.captures[0].image);
  CHECK(*ds.captures[0].image == fs::path("/data/cell/captures/00_origin.png"));
  CHECK_FALSE(ds.captures[1].image);
  CHECK(ds.captures[1].robot_mm.isApprox(Eigen::Vector3d(330, 370, 347)));
  CHECK(ds.captures[2].line == 20);
  REQUIRE(ds.contacts.size() == 1);
  CHECK(ds.contacts[0].marker == MarkerRef{6, 0, -1});
  CHECK(ds.board.index(ds.contacts[0].marker) == 54);
  CHECK(ds.contacts[0].base_mm.isApprox(Eigen::Vector3d(358.73, 131.83, 4.01)));
  REQUIRE(ds.checks.size() == 1);
  CHECK(ds.checks[0].marker.toString() == "[3, 4]");
}

TEST_CASE("optional keys take their defaults", "[dataset]") {
  std::string text = kSpecExample;
  for (const std::string& line : {std::string("units: mm\n"), std::string("mounting: eye_in_hand\n"),
                                  std::string("sensor:\n  cloud_units: mm\n"),
                                  std::string("tool_rotation: [[1,0,0],[0,1,0],[0,0,1]]\n")}) {
    text.erase(text.find(line), line.size());
  }
  text.erase(text.find("checks:"));
  const Dataset ds = parseDataset(text, "d/dataset.yaml");
  CHECK(ds.cloud_units == filters::CloudUnits::automatic);
  CHECK(ds.base_R_tool.isIdentity());
  CHECK(ds.checks.empty());
  CHECK(ds.captures[1].cloud == fs::path("d/captures/01_x.pcd"));
}

TEST_CASE("absolute capture paths stay absolute", "[dataset]") {
  const Dataset ds = parseDataset(edited("captures/01_x.pcd", "/mnt/scans/x.pcd"), "/data/cell/dataset.yaml");
  CHECK(ds.captures[1].cloud == fs::path("/mnt/scans/x.pcd"));
}

TEST_CASE("a ChArUco board is described by its squares, and markers by corner id", "[dataset]") {
  std::string text = edited("  pattern: chessboard\n  rows: 7\n  cols: 9\n  spacing: 15.0\n",
                            "  pattern: charuco\n  squares_x: 5\n  squares_y: 7\n  square: 30\n  marker: 22.5\n"
                            "  dictionary: DICT_6X6_250\n");
  text.replace(text.find("marker: [6, 0]"), 14, "marker: 17");
  text.replace(text.find("marker: [3, 4]"), 14, "marker: 0");
  const Dataset ds = parseDataset(text, "d/dataset.yaml");
  CHECK(ds.board.pattern == Pattern::charuco);
  CHECK(ds.board.rows == 6);
  CHECK(ds.board.cols == 4);
  CHECK(ds.board.markerCount() == 24);
  CHECK(ds.board.dictionary == "DICT_6X6_250");
  CHECK(ds.contacts[0].marker.isId());
  CHECK(ds.board.index(ds.contacts[0].marker) == 17);

  std::string outside = text;
  outside.replace(outside.find("marker: 17"), 10, "marker: 24");
  CHECK_THAT(parseError(outside), Contains("corner id 24 is not on the board"));
  std::string grid = text;
  grid.replace(grid.find("marker: 17"), 10, "marker: [1, 2]");
  CHECK_THAT(parseError(grid), Contains("corner id"));
}

TEST_CASE("errors name the file, the line and the key", "[dataset][errors]") {
  struct Case { std::string text; std::vector<std::string> words; };
  const std::vector<Case> cases{
      {edited("units: mm", "unit: mm"), {"dataset.yaml:2:", "'unit'", "unknown key"}},
      {edited("    robot: [330.0, 370.0, 347.0]", "    robot: [330.0, 370.0, 347.0]\n    rotation: 3"),
       {"dataset.yaml:20:", "'captures[1].rotation'", "unknown key"}},
      {edited("rows: 7", "rows: seven"), {"dataset.yaml:8:", "'board.rows'", "whole number", "seven"}},
      {edited("rows: 7", "rows: 7.5"), {"'board.rows'", "whole number"}},
      {edited("[330.0, 370.0, 347.0]", "[330.0, 370.0]"), {"dataset.yaml:19:", "'captures[1].robot'", "3 numbers"}},
      {edited("[330.0, 370.0, 347.0]", "[330.0, abc, 347.0]"), {"'captures[1].robot[1]'", "number", "abc"}},
      {edited("spacing: 15.0", "spacing: -1"), {"'board.spacing'", "positive"}},
      {edited("    cloud: captures/01_x.pcd\n", ""), {"dataset.yaml:17:", "'captures[1].cloud'", "missing"}},
      {edited("format: gantrycal-dataset/1\n", ""), {"'format'", "missing"}},
      {edited("gantrycal-dataset/1", "gantrycal-dataset/2"), {"dataset.yaml:1:", "'format'", "gantrycal-dataset/1"}},
      {edited("id: y", "id: x"), {"dataset.yaml:20:", "'captures[2].id'", "'x' is used twice", "line 17"}},
      {edited("marker: [6, 0]", "marker: [7, 0]"), {"dataset.yaml:24:", "'contacts[0].marker'", "outside the 7 x 9 grid"}},
      {edited("marker: [3, 4]", "marker: [3, 9]"), {"'checks[0].marker'", "outside"}},
      {edited("marker: [6, 0]", "marker: 6"), {"'contacts[0].marker'", "[row, col]"}},
      {edited("  - id: y\n    cloud: captures/02_y.pcd\n    robot: [270.0, 430.0, 347.0]\n", ""),
       {"'captures'", "has 2", "at least 3"}},
      {edited("contacts:\n  - marker: [6, 0]\n    base: [358.73, 131.83, 4.01]\n", "contacts: []\n"),
       {"'contacts'", "is empty", "touch at least one marker"}},
      {edited("contacts:\n  - marker: [6, 0]\n    base: [358.73, 131.83, 4.01]\n", ""), {"'contacts'", "missing"}},
      {edited("pattern: chessboard", "pattern: dots"), {"'board.pattern'", "unknown pattern 'dots'"}},
      {edited("cloud_units: mm", "cloud_units: cm"), {"'sensor.cloud_units'", "mm, m or auto"}},
      {edited("units: mm", "units: inch"), {"'units'", "only 'mm'"}},
      {edited("mounting: eye_in_hand", "mounting: sideways"), {"'mounting'", "eye_in_hand", "eye_to_hand", "sideways"}},
      // A fixed sensor has no robot positions: the spec's eye_in_hand example relabelled is refused at its first robot.
      {edited("mounting: eye_in_hand", "mounting: eye_to_hand"),
       {"dataset.yaml:16:", "'captures[0].robot'", "eye_to_hand has no robot positions", "remove 'robot'"}},
      {edited("[[1,0,0],[0,1,0],[0,0,1]]", "[[1,0,0],[0,1,0],[0,0,2]]"), {"'tool_rotation'", "not a rotation"}},
      {edited("[[1,0,0],[0,1,0],[0,0,1]]", "[[1,0,0],[0,1,0],[0,0,-1]]"), {"'tool_rotation'", "not a rotation"}},
      {edited("  rows: 7\n", "  rows: 7\n  rows: 8\n"), {"dataset.yaml:9:", "'board.rows'", "given twice"}},
      {edited("  spacing: 15.0\n", "  spacing: 15.0\n  squares_x: 5\n"), {"'board.squares_x'", "only for pattern: charuco"}},
      {edited("board:\n", "board: 3\nboard2:\n"), {"'board2'", "unknown key"}},
      {edited("  - id: origin", "  - id: origin\n   bad: [indent"), {"dataset.yaml:", "not valid YAML"}},
      {"", {"dataset.yaml", "empty"}},
      {"- a\n- b\n", {"dataset.yaml:1:", "expected a mapping"}},
      // A robot value of 1e300 (an exponent typo) is bad input, not a move of 1e300 mm.
      {edited("[330.0, 370.0, 347.0]", "[1e300, 370.0, 347.0]"),
       {"dataset.yaml:19:", "'captures[1].robot[0]'", "1e+300 mm is beyond any gantry's travel"}},
      {edited("[402.11, 171.90, 4.02]", "[402.11, -2e6, 4.02]"), {"'checks[0].base[1]'", "beyond any gantry's travel"}},
  };
  for (const auto& c : cases) {
    const std::string msg = parseError(c.text);
    INFO(msg);
    CHECK_THAT(msg, Contains("/data/cell/dataset.yaml"));
    for (const auto& w : c.words) CHECK_THAT(msg, Contains(w));
  }
}

TEST_CASE("loadDataset takes the folder or the file, and says when neither is there", "[dataset]") {
  const auto dir = test::scratchDir("dataset_load");
  writeFileAtomically(dir / "dataset.yaml", kSpecExample);
  CHECK(loadDataset(dir).captures.size() == 3);
  CHECK(loadDataset(dir / "dataset.yaml").captures[0].cloud == (dir / "captures/00_origin.pcd").lexically_normal());
  const auto empty = test::scratchDir("dataset_load_empty");
  try {
    loadDataset(empty);
    FAIL("no error");
  } catch (const DatasetError& e) {
    CHECK_THAT(e.what(), Contains("no dataset.yaml in this folder"));
  }
  CHECK_THROWS_WITH(loadDataset(empty / "missing.yaml"), Contains("missing.yaml") && Contains("not found"));
  // A folder where dataset.yaml should be a file: said so, not "the file is empty".
  const auto folder = test::scratchDir("dataset_load_folder");
  fs::create_directories(folder / "dataset.yaml");
  CHECK_THROWS_WITH(loadDataset(folder), Contains("dataset.yaml") && Contains("is a folder, not a file"));
  // A named pipe would block the read for ever: named as such instead (issue 26).
  const auto pipe = test::scratchDir("dataset_load_fifo");
  REQUIRE(::mkfifo((pipe / "dataset.yaml").c_str(), 0600) == 0);
  CHECK_THROWS_WITH(loadDataset(pipe), Contains("dataset.yaml") && Contains("is a named pipe (FIFO), not a file"));
}

TEST_CASE("a second YAML document in dataset.yaml is refused at its line, an empty one is not", "[dataset]") {
  const auto dir = test::scratchDir("dataset_second_document");
  const std::string text = kSpecExample;
  const auto lines = [](const std::string& s) { return std::count(s.begin(), s.end(), '\n'); };
  // Content after '---' or '...': everything after it would be silently ignored by a YAML parser.
  for (const char* marker : {"---", "...", "--- # the second cell"}) {
    INFO(marker);
    const std::string second = text + marker + "\ncaptures: []\n";
    const std::string expected = ":" + std::to_string(lines(text) + 1) + ": a second YAML document starts here";
    CHECK_THROWS_WITH(parseDataset(second, dir / "dataset.yaml"), Contains(expected) && Contains("one document per file"));
  }
  // A leading '---', a trailing one, a trailing '...' and comments after them are one document.
  CHECK(parseDataset("---\n" + text, dir / "dataset.yaml").captures.size() == 3);
  CHECK(parseDataset(text + "---\n# nothing more\n", dir / "dataset.yaml").captures.size() == 3);
  CHECK(parseDataset(text + "...\n", dir / "dataset.yaml").captures.size() == 3);
  // '---' inside a value is text, not a marker.
  CHECK(parseDataset(text + "# ---\n", dir / "dataset.yaml").captures.size() == 3);
}

TEST_CASE("saveDataset writes what loadDataset reads back", "[dataset]") {
  const auto dir = test::scratchDir("dataset_roundtrip");
  Dataset ds = parseDataset(kSpecExample, dir / "dataset.yaml");
  ds.cloud_units = filters::CloudUnits::m;
  ds.captures[1].id = "x: with: colons";
  ds.base_R_tool = Eigen::Matrix3d::Identity();
  ds.base_R_tool << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  ds.checks.push_back({MarkerRef{0, 8, -1}, Eigen::Vector3d(1.0 / 3.0, -2.5, 1e-7), 0, std::nullopt, {}, false, Eigen::Matrix3d::Zero()});
  saveDataset(ds, dir / "dataset.yaml");
  const Dataset back = loadDataset(dir);
  CHECK(back.cloud_units == filters::CloudUnits::m);
  CHECK(back.captures[1].id == "x: with: colons");
  CHECK(back.captures[0].cloud == ds.captures[0].cloud);
  CHECK(back.captures[0].image == ds.captures[0].image);
  CHECK(back.base_R_tool.isApprox(ds.base_R_tool));
  REQUIRE(back.checks.size() == 2);
  CHECK(back.checks[1].marker == MarkerRef{0, 8, -1});
  CHECK((back.checks[1].base_mm - ds.checks[1].base_mm).norm() < 1e-10);
  CHECK(readFile(dir / "dataset.yaml").find("captures/00_origin.pcd") != std::string::npos);  // relative paths
}

TEST_CASE("dataset: sensor.depth_kind is z or range, z when absent, and survives saveDataset", "[dataset][depth]") {
  const std::string depth_text = R"(format: gantrycal-dataset/1
units: mm
mounting: eye_in_hand
sensor:
  depth_units: 0.1
  intrinsics: {fx: 850, fy: 850, cx: 319.5, cy: 255.5}
board: {pattern: chessboard, rows: 7, cols: 9, spacing: 15.0}
captures:
  - {id: origin, depth: captures/00_origin.depth.png, image: captures/00_origin.png, robot: [270, 370, 347]}
  - {id: x, depth: captures/01_x.depth.png, image: captures/01_x.png, robot: [330, 370, 347]}
  - {id: y, depth: captures/02_y.depth.png, image: captures/02_y.png, robot: [270, 430, 347]}
contacts:
  - {marker: [6, 0], base: [358.73, 131.83, 4.01]}
)";
  auto with_kind = [&](const std::string& kind) {
    std::string text = depth_text;
    text.insert(text.find("  intrinsics:"), "  depth_kind: " + kind + "\n");
    return text;
  };

  const Dataset absent = parseDataset(depth_text, "/data/cell/dataset.yaml");
  CHECK_FALSE(absent.depth_kind);
  CHECK(absent.depthKind() == filters::DepthKind::z);
  REQUIRE(captureLoadOptions(absent, absent.captures[0]).depth);
  CHECK(captureLoadOptions(absent, absent.captures[0]).depth->kind == filters::DepthKind::z);
  CHECK(absent.warnings.empty());
  for (const auto& [word, kind] : {std::pair{"z", filters::DepthKind::z}, std::pair{"range", filters::DepthKind::range}}) {
    CAPTURE(word);
    const Dataset ds = parseDataset(with_kind(word), "/data/cell/dataset.yaml");
    REQUIRE(ds.depth_kind);
    CHECK(*ds.depth_kind == kind);
    CHECK(captureLoadOptions(ds, ds.captures[2]).depth->kind == kind);
    CHECK(ds.warnings.empty());
  }
  // Anything else: refused, naming the file, the line, the key and the two values it takes.
  for (const char* other : {"radial", "Z", "distance", "''"}) {
    CAPTURE(other);
    const std::string msg = parseError(with_kind(other));
    CHECK_THAT(msg, Contains("/data/cell/dataset.yaml:6:"));
    CHECK_THAT(msg, Contains("'sensor.depth_kind'"));
    CHECK_THAT(msg, Contains("use z (") && Contains("or range ("));
  }
  // Without a depth capture it is ignored, with a warning, as intrinsics and depth_units are.
  const Dataset pcd = parseDataset(edited("  cloud_units: mm\n", "  cloud_units: mm\n  depth_kind: range\n"),
                                   "/data/cell/dataset.yaml");
  REQUIRE(pcd.warnings.size() == 1);
  CHECK_THAT(pcd.warnings[0], Contains("sensor.depth_kind is used only by captures given as 'depth:'") &&
                                  Contains("it is ignored"));
  CHECK_FALSE(captureLoadOptions(pcd, pcd.captures[0]).depth);

  // Written back when given, and only then (a dataset without it keeps its bytes).
  const auto dir = test::scratchDir("dataset_depth_kind");
  saveDataset(parseDataset(with_kind("range"), dir / "dataset.yaml"), dir / "dataset.yaml");
  CHECK(readFile(dir / "dataset.yaml").find("depth_kind: range") != std::string::npos);
  CHECK(loadDataset(dir).depth_kind == filters::DepthKind::range);
  CHECK(loadSensorSection(dir).depthKind() == filters::DepthKind::range);  // what locate --depth reads
  saveDataset(absent, dir / "dataset.yaml");
  CHECK(readFile(dir / "dataset.yaml").find("depth_kind") == std::string::npos);
  CHECK_FALSE(loadDataset(dir).depth_kind);
}

TEST_CASE("writeFileAtomically replaces whole files and reports an unwritable folder", "[file_io]") {
  const auto dir = test::scratchDir("atomic");
  writeFileAtomically(dir / "a.txt", "first");
  writeFileAtomically(dir / "a.txt", "second");
  CHECK(readFile(dir / "a.txt") == "second");
  CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 1);  // no temporary left
  CHECK_THROWS_WITH(writeFileAtomically(dir / "no/such/dir/a.txt", "x"), Contains("cannot write") && Contains("a.txt"));
}

TEST_CASE("dataset: a capture or a touch listed twice is refused, a repeat position is a warning", "[dataset][errors]") {
  // The same cloud under two ids would count as two views of the board.
  CHECK_THAT(parseError(edited("cloud: captures/01_x.pcd", "cloud: captures/./00_origin.pcd")),
             Contains("dataset.yaml:18: 'captures[1].cloud'") && Contains("the same file as capture 'origin'"));
  CHECK_THAT(parseError(edited("    cloud: captures/01_x.pcd\n", "    cloud: captures/01_x.pcd\n    image: captures/00_origin.png\n")),
             Contains("'captures[1].image'") && Contains("capture 'origin'"));
  // The same marker touched twice would count as two agreeing contacts.
  CHECK_THAT(parseError(edited("checks:\n", "  - marker: [6, 0]\n    base: [358.74, 131.83, 4.01]\nchecks:\n")),
             Contains("'contacts[1].marker'") && Contains("marker [6, 0] is already contacts[0]"));
  CHECK_THAT(parseError(kSpecExample + "  - marker: [3, 4]\n    base: [402.11, 171.90, 4.02]\n"),
             Contains("'checks[1].marker'") && Contains("already checks[0]"));
  // A check on a contact's marker, and two captures at one robot position: accepted, with a word.
  const Dataset ds = parseDataset(
      edited("  - marker: [3, 4]\n    base: [402.11", "  - marker: [6, 0]\n    base: [402.11")
          .replace(kSpecExample.find("[330.0, 370.0, 347.0]"), 21, "[270.0, 370.0, 347.0]"),
      "/data/cell/dataset.yaml");
  REQUIRE(ds.warnings.size() == 2);
  CHECK_THAT(ds.warnings[0], Contains("captures 'origin' and 'x' were taken at the same robot position"));
  CHECK_THAT(ds.warnings[1], Contains("checks[0] touches marker [6, 0], which contacts[0] already touches"));
  CHECK(parseDataset(kSpecExample, "/data/cell/dataset.yaml").warnings.empty());
}

TEST_CASE("dataset: contacts in centimetres or inches are named like metres", "[dataset][errors]") {
  // [0, 0] and [6, 8] lie 15 * sqrt(6^2 + 8^2) = 150 mm apart on the board; written 15 cm or
  // 5.906 in apart, the contacts are 10 or 25.4 times too close.
  auto contacts = [](double scale) {
    return "contacts:\n  - marker: [0, 0]\n    base: [" + std::to_string(400.0 / scale) + ", " + std::to_string(100.0 / scale) +
           ", " + std::to_string(4.0 / scale) + "]\n  - marker: [6, 8]\n    base: [" + std::to_string(490.0 / scale) +
           ", " + std::to_string(220.0 / scale) + ", " + std::to_string(4.0 / scale) + "]\n";
  };
  auto with = [&](double scale) {
    return edited("contacts:\n  - marker: [6, 0]\n    base: [358.73, 131.83, 4.01]\n", contacts(scale));
  };
  CHECK(parseDataset(with(1.0), "/data/cell/dataset.yaml").contacts.size() == 2);
  CHECK_THAT(parseError(with(10.0)), Contains("'contacts'") && Contains("look like centimetres") && Contains("multiply by 10)"));
  CHECK_THAT(parseError(with(25.4)), Contains("look like inches") && Contains("multiply by 25.4)"));
  CHECK_THAT(parseError(with(1000.0)), Contains("look like metres") && Contains("multiply by 1000)"));
}

namespace {

// The eye_to_hand example of the spec (shared/spec/dataset-format.md, "Mounting eye_to_hand"),
// with the 4 corners touched and a check.
const std::string kFixedSensor = R"(format: gantrycal-dataset/1
units: mm
mounting: eye_to_hand
board:
  pattern: chessboard
  rows: 7
  cols: 9
  spacing: 15.0
captures:
  - id: a
    cloud: captures/00.pcd
  - id: b
    cloud: captures/01.pcd
contacts:
  - marker: [0, 0]
    base: [212.4, 301.7, 4.0]
  - marker: [0, 8]
    base: [332.4, 301.7, 4.0]
  - marker: [6, 0]
    base: [212.4, 211.7, 4.0]
  - marker: [6, 8]
    base: [332.4, 211.7, 4.0]
checks:
  - marker: [3, 4]
    base: [272.4, 256.7, 4.0]
)";

}  // namespace

TEST_CASE("dataset: mounting eye_to_hand has captures without robot and at least 3 contacts", "[dataset][eye_to_hand]") {
  const auto dir = test::scratchDir("dataset_eye_to_hand");
  const Dataset ds = parseDataset(kFixedSensor, dir / "dataset.yaml");
  CHECK(ds.mounting == Mounting::eye_to_hand);
  CHECK(std::string(transformName(ds.mounting)) == "base_T_sensor");
  REQUIRE(ds.captures.size() == 2);
  CHECK(ds.captures[1].robot_mm == Eigen::Vector3d::Zero());
  CHECK(ds.contacts.size() == 4);
  CHECK(ds.warnings.empty());  // no "same robot position" warning: there is no robot
  // One capture is enough.
  auto edited = [&](const std::string& from, const std::string& to) {
    std::string t = kFixedSensor;
    const auto at = t.find(from);
    REQUIRE(at != std::string::npos);
    return t.replace(at, from.size(), to);
  };
  CHECK(parseDataset(edited("  - id: b\n    cloud: captures/01.pcd\n", ""), dir / "dataset.yaml").captures.size() == 1);
  // Written back without robot keys, read again the same.
  saveDataset(ds, dir / "dataset.yaml");
  const std::string text = readFile(dir / "dataset.yaml");
  CHECK_THAT(text, Contains("mounting: eye_to_hand"));
  CHECK_THAT(text, !Contains("robot"));
  const Dataset back = loadDataset(dir);
  CHECK(back.mounting == Mounting::eye_to_hand);
  CHECK(back.contacts.size() == 4);
  CHECK(back.checks.size() == 1);

  struct Bad {
    std::string text;
    std::vector<std::string> words;
  };
  const std::vector<Bad> cases = {
      {edited("    cloud: captures/01.pcd\n", "    cloud: captures/01.pcd\n    robot: [0, 0, 0]\n"),
       {"'captures[1].robot'", "eye_to_hand has no robot positions"}},
      {edited("captures:\n  - id: a\n    cloud: captures/00.pcd\n  - id: b\n    cloud: captures/01.pcd\n", "captures: []\n"),
       {"'captures'", "is empty", "at least once"}},
      {edited("base: [332.4, 301.7, 4.0]", "base: [0.3324, 0.3017, 0.004]"), {"'contacts[1].base'", "metres", "1000"}},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    INFO("case " << i);
    try {
      parseDataset(cases[i].text, dir / "dataset.yaml");
      FAIL("no error");
    } catch (const DatasetError& e) {
      INFO(e.what());
      for (const auto& w : cases[i].words) CHECK_THAT(e.what(), Contains(w));
    }
  }
  // Two contacts: not enough for a fixed sensor (bad input, naming what to touch).
  std::string two = kFixedSensor;
  const std::string drop = "  - marker: [6, 0]\n    base: [212.4, 211.7, 4.0]\n  - marker: [6, 8]\n    base: [332.4, 211.7, 4.0]\n";
  two.erase(two.find(drop), drop.size());
  CHECK_THROWS_WITH(parseDataset(two, dir / "dataset.yaml"),
                    Contains("'contacts'") && Contains("has 2") && Contains("at least 3 touched markers not on one line"));
}

TEST_CASE("dataset: robot_axes converts robot positions and touches into the right-handed base, and back when written",
          "[dataset][robot_axes]") {
  const Dataset plain = parseDataset(kSpecExample, "/data/cell/dataset.yaml");
  CHECK_FALSE(plain.robot_axes_given);
  CHECK(plain.robot_axes.identity());
  // The same cell read by a controller whose Z counts downwards.
  std::string text = edited("tool_rotation:", "robot_axes: [x, y, -z]\ntool_rotation:");
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{"[270.0, 370.0, 347.0]", "[270.0, 370.0, -347.0]"},
        {"[330.0, 370.0, 347.0]", "[330.0, 370.0, -347.0]"},
        {"[270.0, 430.0, 347.0]", "[270.0, 430.0, -347.0]"},
        {"[358.73, 131.83, 4.01]", "[358.73, 131.83, -4.01]"},
        {"[402.11, 171.90, 4.02]", "[402.11, 171.90, -4.02]"}}) {
    const auto pos = text.find(from);
    REQUIRE(pos != std::string::npos);
    text.replace(pos, from.size(), to);
  }
  const auto dir = test::scratchDir("dataset_robot_axes");
  const Dataset ds = parseDataset(text, dir / "dataset.yaml");
  CHECK(ds.robot_axes_given);
  CHECK(ds.robot_axes.toString() == "[x, y, -z]");
  for (std::size_t k = 0; k < 3; ++k) CHECK(ds.captures[k].robot_mm.isApprox(plain.captures[k].robot_mm));
  CHECK(ds.contacts[0].base_mm.isApprox(plain.contacts[0].base_mm));
  CHECK(ds.checks[0].base_mm.isApprox(plain.checks[0].base_mm));
  // Written back in the controller's axes, as the user wrote them.
  saveDataset(ds, dir / "dataset.yaml");
  const std::string written = readFile(dir / "dataset.yaml");
  CHECK_THAT(written, Contains("robot_axes: [x, y, -z]"));
  CHECK_THAT(written, Contains("robot: [270, 370, -347]"));
  const Dataset back = loadDataset(dir);
  CHECK(back.robot_axes_given);
  CHECK(back.captures[1].robot_mm.isApprox(plain.captures[1].robot_mm));
  CHECK(back.checks[0].base_mm.isApprox(plain.checks[0].base_mm));
  // Malformed: named with the key and what to write.
  CHECK_THAT(parseError(edited("tool_rotation:", "robot_axes: [x, y]\ntool_rotation:")),
             Contains("'robot_axes'") && Contains("expected 3 entries"));
  CHECK_THAT(parseError(edited("tool_rotation:", "robot_axes: [x, -x, z]\ntool_rotation:")),
             Contains("named twice"));
  CHECK_THAT(parseError(edited("tool_rotation:", "robot_axes: x\ntool_rotation:")), Contains("e.g. [x, y, -z]"));
  CHECK_THAT(parseError(edited("tool_rotation:", "robot_axes: [x, y, up]\ntool_rotation:")),
             Contains("entry 3 is 'up'"));
}
